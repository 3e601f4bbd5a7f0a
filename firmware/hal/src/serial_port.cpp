#include "sw/hal/serial_port.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <map>

namespace sw::hal {
namespace {
const std::map<int, speed_t> kBauds = {{1200, B1200},     {2400, B2400},     {4800, B4800},   {9600, B9600},
                                       {19200, B19200},   {38400, B38400},   {57600, B57600}, {115200, B115200},
                                       {230400, B230400}, {460800, B460800}, {921600, B921600}};
}

int nearest_baud(int baud) {
  int best = kBauds.begin()->first;
  for (const auto& [rate, constant] : kBauds)
    if (std::abs(rate - baud) < std::abs(best - baud)) best = rate;
  return best;
}

SerialPort::~SerialPort() { close(); }

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool SerialPort::open(const std::string& device, const SerialSettings& s, std::string& error, std::string& warning) {
  close();
  const auto baud = kBauds.find(s.baud);
  if (baud == kBauds.end()) {
    error = device + ": unsupported baud rate " + std::to_string(s.baud);
    return false;
  }
  fd_ = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd_ < 0) {
    error = device + ": " + std::strerror(errno);
    return false;
  }
  termios t{};
  if (tcgetattr(fd_, &t) != 0) {
    error = device + ": not a terminal (" + std::strerror(errno) + ")";
    close();
    return false;
  }
  cfmakeraw(&t);
  cfsetispeed(&t, baud->second);
  cfsetospeed(&t, baud->second);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(PARENB | PARODD | CSTOPB);
  if (s.parity == 'E') t.c_cflag |= PARENB;
  if (s.parity == 'O') t.c_cflag |= PARENB | PARODD;
  if (s.stop_bits == 2) t.c_cflag |= CSTOPB;
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (tcsetattr(fd_, TCSANOW, &t) != 0) {
    error = device + ": the settings were refused (" + std::strerror(errno) + ")";
    close();
    return false;
  }
  if (s.rs485) {
    serial_rs485 rs{};
    rs.flags = SER_RS485_ENABLED | SER_RS485_RTS_ON_SEND;
    if (ioctl(fd_, TIOCSRS485, &rs) != 0) warning = device + ": no RS-485 mode in this driver (" + std::strerror(errno) + ")";
  }
  return true;
}

long SerialPort::read(std::uint8_t* buf, std::size_t n, int timeout_ms) {
  if (fd_ < 0) return -1;
  pollfd p{fd_, POLLIN, 0};
  const int r = poll(&p, 1, timeout_ms);
  if (r == 0) return 0;
  if (r < 0) return errno == EINTR ? 0 : -1;
  if (p.revents & (POLLERR | POLLNVAL)) return -1;
  const ssize_t got = ::read(fd_, buf, n);
  if (got < 0) return errno == EAGAIN || errno == EINTR ? 0 : -1;
  if (got == 0 && (p.revents & POLLHUP)) return -1;  // the other end went away (cable pulled)
  return static_cast<long>(got);
}

bool SerialPort::write(const std::uint8_t* buf, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd_, buf, n);
    if (w < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      return false;
    }
    buf += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

}  // namespace sw::hal
