// The serial port over a real pseudo-terminal pair.
#include <gtest/gtest.h>
#include <pty.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <memory>

#include "sw/hal/serial_port.hpp"

namespace sw::hal {
namespace {

struct Pty {
  int master = -1, slave = -1;
  std::string path;
  Pty() {
    char name[256];
    EXPECT_EQ(openpty(&master, &slave, name, nullptr, nullptr), 0);
    path = name;
  }
  ~Pty() {
    if (master >= 0) close(master);
    if (slave >= 0) close(slave);
  }
};

TEST(SerialPort, BytesCrossThePairBothWaysAndReadsTimeOut) {
  Pty pty;
  SerialPort port;
  std::string err, warn;
  ASSERT_TRUE(port.open(pty.path, {115200, 'N', 1, false}, err, warn)) << err;
  const std::uint8_t out[] = {0x00, 0xC0, 0xDB, 0xFF, 0x7E};
  ASSERT_TRUE(port.write(out, sizeof out));
  std::uint8_t got[16];
  ASSERT_EQ(::read(pty.master, got, sizeof got), static_cast<ssize_t>(sizeof out));
  EXPECT_EQ(std::memcmp(got, out, sizeof out), 0);
  const std::uint8_t in[] = {1, 2, 3};
  ASSERT_EQ(::write(pty.master, in, 3), 3);
  std::uint8_t back[8];
  EXPECT_EQ(port.read(back, sizeof back, 500), 3);
  EXPECT_EQ(back[2], 3);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(port.read(back, sizeof back, 100), 0);  // nothing: a timeout, not an error
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(90));
}

TEST(SerialPort, BadDeviceAndBaudGetAReasonAndRs485OnAPtyIsOnlyAWarning) {
  SerialPort port;
  std::string err, warn;
  EXPECT_FALSE(port.open("/dev/nonexistent-tty", {}, err, warn));
  EXPECT_NE(err.find("/dev/nonexistent-tty"), std::string::npos);
  Pty pty;
  err.clear();
  EXPECT_FALSE(port.open(pty.path, {123456, 'N', 1, false}, err, warn));
  EXPECT_NE(err.find("baud"), std::string::npos);
  err.clear();
  EXPECT_TRUE(port.open(pty.path, {19200, 'N', 1, true}, err, warn)) << err;
  EXPECT_NE(warn.find("RS-485"), std::string::npos);
}

TEST(SerialPort, APulledCableIsAnErrorNotATimeout) {
  auto pty = std::make_unique<Pty>();
  SerialPort port;
  std::string err, warn;
  ASSERT_TRUE(port.open(pty->path, {}, err, warn));
  close(pty->master);
  pty->master = -1;
  std::uint8_t b[4];
  EXPECT_EQ(port.read(b, sizeof b, 200), -1);
}

}  // namespace
}  // namespace sw::hal
