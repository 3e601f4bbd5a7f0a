#include "modbus/modbus_server.hpp"

#include <sys/select.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "modbus_map.hpp"
#include "sw/version.hpp"

namespace sw::app {
namespace mm = modbus_map;

namespace {

using mm::put_f32;
using mm::put_u16;
void put_str(std::uint16_t* r, int a, int words, const char* s) {
  const std::size_t n = std::strlen(s);
  for (int k = 0; k < words; ++k) {
    const std::size_t i = 2 * static_cast<std::size_t>(k);
    const auto hi = static_cast<std::uint8_t>(i < n ? s[i] : 0), lo = static_cast<std::uint8_t>(i + 1 < n ? s[i + 1] : 0);
    r[a + k] = static_cast<std::uint16_t>(hi << 8 | lo);
  }
}

int parse_version(const char* v, int which) {
  int parts[3] = {0, 0, 0};
  std::sscanf(v, "%d.%d.%d", &parts[0], &parts[1], &parts[2]);
  return parts[which];
}

}  // namespace

ModbusServer::ModbusServer(std::string bind, int port, WriteHandler on_write)
    : bind_(std::move(bind)), port_(port), on_write_(std::move(on_write)) {}

ModbusServer::~ModbusServer() { stop(); }

bool ModbusServer::start(std::string& error) {
  ctx_ = modbus_new_tcp(bind_.c_str(), port_);
  map_ = modbus_mapping_new(0, 0, mm::kHoldingRegisters, mm::kInputRegisters);
  if (!ctx_ || !map_) {
    error = "modbus: cannot allocate the context";
    return false;
  }
  std::uint16_t* ir = map_->tab_input_registers;
  put_str(ir, mm::kIr_vendor, 8, mm::kValue_vendor);
  put_str(ir, mm::kIr_model, 8, mm::kValue_model);
  put_u16(ir, mm::kIr_fw_major, static_cast<std::uint16_t>(parse_version(build::kVersion, 0)));
  put_u16(ir, mm::kIr_fw_minor, static_cast<std::uint16_t>(parse_version(build::kVersion, 1)));
  put_u16(ir, mm::kIr_fw_patch, static_cast<std::uint16_t>(parse_version(build::kVersion, 2)));
  put_u16(ir, mm::kIr_map_version, mm::kMapVersion);
  put_f32(ir, mm::kIr_test_float, mm::kValue_test_float);
  if (has_initial_) publish(initial_);
  listen_fd_ = modbus_tcp_listen(ctx_, 16);
  if (listen_fd_ < 0) {
    error = "modbus: cannot listen on " + bind_ + ":" + std::to_string(port_) + ": " + modbus_strerror(errno);
    return false;
  }
  if (pipe(wake_) != 0) {
    error = "modbus: pipe failed";
    return false;
  }
  thread_ = std::thread([this] { loop(); });
  return true;
}

bool ModbusServer::start_rtu(const Rtu& r, std::string& error) {
  rtu_ = modbus_new_rtu(r.device.c_str(), r.baud, r.parity, 8, r.stop_bits);
  if (!rtu_) {
    error = "modbus rtu: bad serial settings for " + r.device;
    return false;
  }
  modbus_set_slave(rtu_, r.slave_id);
  if (modbus_connect(rtu_) != 0) {
    error = "modbus rtu: cannot open " + r.device + ": " + modbus_strerror(errno);
    modbus_free(rtu_);
    rtu_ = nullptr;
    return false;
  }
  if (r.rs485 && modbus_rtu_set_serial_mode(rtu_, MODBUS_RTU_RS485) != 0)
    error = "modbus rtu: RS-485 mode not available on " + r.device + " (" + modbus_strerror(errno) + ")";
  // a short receive timeout lets the thread notice stop()
  modbus_set_indication_timeout(rtu_, 0, 200000);
  rtu_thread_ = std::thread([this] { rtu_loop(); });
  return true;
}

void ModbusServer::rtu_loop() {
  while (!stop_) serve(rtu_, -1);
}

void ModbusServer::stop() {
  stop_ = true;
  if (thread_.joinable()) {
    (void)!write(wake_[1], "x", 1);
    thread_.join();
  }
  if (rtu_thread_.joinable()) rtu_thread_.join();
  if (rtu_) {
    modbus_close(rtu_);
    modbus_free(rtu_);
    rtu_ = nullptr;
  }
  if (listen_fd_ >= 0) close(listen_fd_);
  listen_fd_ = -1;
  for (int& fd : wake_)
    if (fd >= 0) {
      close(fd);
      fd = -1;
    }
  if (map_) modbus_mapping_free(map_);
  map_ = nullptr;
  if (ctx_) modbus_free(ctx_);
  ctx_ = nullptr;
}

void ModbusServer::publish(const Published& p) {
  std::lock_guard lk(mu_);
  if (!map_) {  // before start(): served from the first request on
    initial_ = p;
    has_initial_ = true;
    return;
  }
  mm::encode_published(p, map_->tab_input_registers, map_->tab_registers);
}

void ModbusServer::set_status_bits(std::uint16_t set, std::uint16_t clear) {
  std::lock_guard lk(mu_);
  std::uint16_t& s = map_->tab_input_registers[mm::kIr_status];
  s = static_cast<std::uint16_t>((s | set) & ~clear);
}

void ModbusServer::serve(modbus_t* ctx, int fd) {
  std::uint8_t q[MODBUS_TCP_MAX_ADU_LENGTH];
  if (fd >= 0) modbus_set_socket(ctx, fd);
  const int rc = modbus_receive(ctx, q);
  if (rc <= 0) return;
  const int h = modbus_get_header_length(ctx);
  const int fc = q[h];
  const int addr = q[h + 1] << 8 | q[h + 2];
  // Writes to holding registers are validated (and acted on) by the owner
  // before libmodbus stores them.
  if (fc == MODBUS_FC_WRITE_SINGLE_REGISTER || fc == MODBUS_FC_WRITE_MULTIPLE_REGISTERS) {
    const int count = fc == MODBUS_FC_WRITE_SINGLE_REGISTER ? 1 : (q[h + 3] << 8 | q[h + 4]);
    const int first_value = fc == MODBUS_FC_WRITE_SINGLE_REGISTER ? h + 3 : h + 6;
    if (addr + count <= mm::kHoldingRegisters) {
      for (int k = 0; k < count; ++k) {
        const auto v = static_cast<std::uint16_t>(q[first_value + 2 * k] << 8 | q[first_value + 2 * k + 1]);
        const int ex = on_write_(addr + k, v);
        if (ex != 0) {
          modbus_reply_exception(ctx, q, static_cast<unsigned>(ex));
          return;
        }
      }
    }
  }
  std::lock_guard lk(mu_);
  modbus_reply(ctx, q, rc, map_);
  map_->tab_registers[mm::kHr_command] = 0;  // commands read back 0
}

void ModbusServer::loop() {
  fd_set all;
  FD_ZERO(&all);
  FD_SET(listen_fd_, &all);
  FD_SET(wake_[0], &all);
  int maxfd = std::max(listen_fd_, wake_[0]);
  std::vector<int> clients;
  while (!stop_) {
    fd_set rd = all;
    if (select(maxfd + 1, &rd, nullptr, nullptr, nullptr) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (stop_) break;
    if (FD_ISSET(listen_fd_, &rd)) {
      const int fd = accept(listen_fd_, nullptr, nullptr);
      if (fd >= 0) {
        FD_SET(fd, &all);
        maxfd = std::max(maxfd, fd);
        clients.push_back(fd);
      }
    }
    for (std::size_t i = 0; i < clients.size();) {
      const int fd = clients[i];
      if (!FD_ISSET(fd, &rd)) {
        ++i;
        continue;
      }
      std::uint8_t peek;
      if (recv(fd, &peek, 1, MSG_PEEK | MSG_DONTWAIT) <= 0) {  // the client went away
        FD_CLR(fd, &all);
        close(fd);
        clients.erase(clients.begin() + static_cast<std::ptrdiff_t>(i));
        continue;
      }
      serve(ctx_, fd);
      ++i;
    }
  }
  for (int fd : clients) close(fd);
}

}  // namespace sw::app
