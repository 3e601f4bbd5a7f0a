#pragma once
// Modbus TCP server (libmodbus) for the register map of
// firmware/app/modbus/register_map.json. Several clients at once (one
// select() loop); every request is answered under the lock that publish()
// takes, so one read never mixes two measurements. Writes to holding
// registers are validated by the owner's handler first: it answers 0 (take
// it), an exception code (1 sealed, 3 illegal value, 4 store failed, 6 busy); libmodbus answers
// exception 2 for addresses outside the map itself.
#include <modbus.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "modbus_map.hpp"

namespace sw::app {

// The published registers, generated from the map (register_map.json).
using Published = modbus_map::Published;

class ModbusServer {
 public:
  // publish() may be called before start(): the first client then already
  // reads the real status, never a zeroed map.
  // (holding register address, value) -> 0 or a Modbus exception code.
  using WriteHandler = std::function<int(int address, std::uint16_t value)>;

  ModbusServer(std::string bind, int port, WriteHandler on_write);
  ~ModbusServer();
  ModbusServer(const ModbusServer&) = delete;
  ModbusServer& operator=(const ModbusServer&) = delete;

  bool start(std::string& error);
  // Also serve Modbus RTU on a serial device (RS-485 mode where the driver
  // supports TIOCSRS485; a pseudo-terminal does not, and that is fine).
  // From the run configuration and the parameter set (docs/run_config.md).
  struct Rtu {
    std::string device;
    int baud = 0;
    char parity = 'N';
    int stop_bits = 0;
    int slave_id = 0;
    bool rs485 = false;
  };
  bool start_rtu(const Rtu& rtu, std::string& error);
  void stop();
  void publish(const Published& p);
  void set_status_bits(std::uint16_t set, std::uint16_t clear);
  [[nodiscard]] int port() const { return port_; }

 private:
  void loop();
  void rtu_loop();
  void serve(modbus_t* ctx, int fd);
  std::string bind_;
  int port_;
  WriteHandler on_write_;
  modbus_t* ctx_ = nullptr;
  modbus_mapping_t* map_ = nullptr;
  int listen_fd_ = -1;
  std::mutex mu_;
  Published initial_;
  bool has_initial_ = false;
  std::thread thread_, rtu_thread_;
  modbus_t* rtu_ = nullptr;
  std::atomic<bool> stop_{false};
  int wake_[2] = {-1, -1};
};

}  // namespace sw::app
