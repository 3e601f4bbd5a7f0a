// The Modbus server's own checks of a request, on its bytes: what
// libmodbus would take on trust (modbus_request.hpp).
#include <gtest/gtest.h>
#include <modbus.h>

#include <vector>

#include "modbus/modbus_request.hpp"

namespace sw::app {
namespace {

using Bytes = std::vector<std::uint8_t>;

RequestCheck check(const Bytes& pdu, int unit = 1, bool tcp = true) { return check_request(unit, pdu.data(), pdu.size(), tcp); }

TEST(ModbusRequest, FramesAreSizedByTheirHeaderAndOnlyModbusTcpHeadersFrame) {
  const Bytes read = {0x12, 0x34, 0, 0, 0, 6, 1, 4, 0, 0, 0, 2};
  for (std::size_t n = 0; n < kMbapHeader; ++n) EXPECT_EQ(mbap_frame_size(read.data(), n), 0) << n;
  EXPECT_EQ(mbap_frame_size(read.data(), read.size()), 12);
  Bytes other = read;
  other[3] = 1;  // protocol 1
  EXPECT_EQ(mbap_frame_size(other.data(), other.size()), -1);
  for (int length : {0, 1, 255, 0xffff}) {
    Bytes b = read;
    b[4] = static_cast<std::uint8_t>(length >> 8);
    b[5] = static_cast<std::uint8_t>(length);
    EXPECT_EQ(mbap_frame_size(b.data(), b.size()), -1) << length;
  }
}

TEST(ModbusRequest, AWholeMultipleWriteGivesItsRegisters) {
  const RequestCheck r = check({16, 0, 1, 0, 2, 4, 0, 2, 0x05, 0xdc});
  EXPECT_EQ(r.verdict, RequestVerdict::kServe);
  EXPECT_EQ(r.address, 1);
  EXPECT_EQ(r.values, (std::vector<std::uint16_t>{2, 1500}));
  const RequestCheck single = check({6, 0, 0, 0, 1});
  EXPECT_EQ(single.address, 0);
  EXPECT_EQ(single.values, (std::vector<std::uint16_t>{1}));
}

// Quantity, byte count and length must agree: a byte count of 0 for one
// register (libmodbus would take the bytes after it, stale from an earlier
// request, as the value), a short or a long frame, a quantity of 0 or 124.
TEST(ModbusRequest, AMultipleWriteWhoseCountsDisagreeIsRefusedWhole) {
  const std::vector<Bytes> bad = {
      {16, 0, 0, 0, 1, 0},                // byte count 0
      {16, 0, 0, 0, 1, 2, 0},             // one byte short
      {16, 0, 0, 0, 1, 2, 0, 1, 7},       // one byte over
      {16, 0, 0, 0, 2, 2, 0, 1},          // byte count for one register, quantity two
      {16, 0, 0, 0, 0, 0},                // quantity 0
      {16, 0, 0},                         // no quantity at all
  };
  for (const Bytes& b : bad) {
    const RequestCheck r = check(b);
    EXPECT_EQ(r.verdict, RequestVerdict::kException) << b.size();
    EXPECT_EQ(r.code, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
    EXPECT_TRUE(r.values.empty());
  }
  Bytes over = {16, 0, 0, 0, 124, 248};
  over.resize(over.size() + 248, 0);
  EXPECT_EQ(check(over).verdict, RequestVerdict::kException);
}

TEST(ModbusRequest, ReadsAndSingleWritesMustHaveTheirLength) {
  EXPECT_EQ(check({4, 0, 0, 0, 2}).verdict, RequestVerdict::kServe);
  EXPECT_EQ(check({3, 0, 0, 0, 126}).verdict, RequestVerdict::kException);  // quantity over 125
  EXPECT_EQ(check({4, 0, 0, 0}).verdict, RequestVerdict::kException);
  EXPECT_EQ(check({6, 0, 0, 0, 1, 0}).verdict, RequestVerdict::kException);
}

TEST(ModbusRequest, MaskAndReadWriteAreIllegalFunctions) {
  for (const Bytes& b : {Bytes{22, 0, 1, 0xff, 0xff, 0, 2}, Bytes{23, 0, 0, 0, 1, 0, 1, 0, 1, 2, 0, 2}}) {
    const RequestCheck r = check(b);
    EXPECT_EQ(r.verdict, RequestVerdict::kException);
    EXPECT_EQ(r.code, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
  }
}

// Unit 0 is the broadcast address: a write to it is refused over TCP and
// dropped without an answer over RTU; a read is served.
TEST(ModbusRequest, ABroadcastWriteIsNeverTaken) {
  const Bytes write = {6, 0, 1, 0, 2};
  const RequestCheck tcp = check(write, 0, true);
  EXPECT_EQ(tcp.verdict, RequestVerdict::kException);
  EXPECT_EQ(tcp.code, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
  EXPECT_EQ(check(write, 0, false).verdict, RequestVerdict::kDrop);
  EXPECT_EQ(check({4, 0, 0, 0, 2}, 0, true).verdict, RequestVerdict::kServe);
  EXPECT_EQ(check(write, 1, false).verdict, RequestVerdict::kServe);
}

TEST(ModbusRequest, OtherFunctionsGoToLibmodbus) {
  EXPECT_EQ(check({1, 0, 0, 0, 1}).verdict, RequestVerdict::kServe);  // coils: libmodbus answers 02
  EXPECT_EQ(check({43, 14, 1, 0}).verdict, RequestVerdict::kServe);   // device identification: 01
}

}  // namespace
}  // namespace sw::app
