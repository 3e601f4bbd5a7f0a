#pragma once
// A serial port through termios: raw 8-bit, baud/parity/stop bits, reads
// with a timeout, RS-485 driver-enable by the kernel (TIOCSRS485) where the
// driver supports it. Used by the service port; Modbus RTU goes through
// libmodbus, which does the same on its own descriptor.
#include <cstddef>
#include <cstdint>
#include <string>

namespace sw::hal {

struct SerialSettings {
  int baud = 115200;
  char parity = 'N';  // N, E, O
  int stop_bits = 1;
  bool rs485 = false;
};

// The rate nearest to `baud` that open() can set (termios' standard rates).
[[nodiscard]] int nearest_baud(int baud);

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // false with `error` set (the device, the setting, the reason). An RS-485
  // request the driver does not support is not fatal: `warning` says so.
  bool open(const std::string& device, const SerialSettings& s, std::string& error, std::string& warning);
  void close();
  // Bytes read (0 on timeout), or -1 on an error of the link.
  long read(std::uint8_t* buf, std::size_t n, int timeout_ms);
  // Writes all bytes; false on an error of the link.
  bool write(const std::uint8_t* buf, std::size_t n);
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

}  // namespace sw::hal
