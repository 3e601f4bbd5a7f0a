#include "modbus/modbus_request.hpp"

#include <modbus.h>

namespace sw::app {
namespace {

constexpr int kBroadcast = 0;
constexpr std::size_t kMaxLengthField = 1 + kMaxPdu;  // unit id and PDU
constexpr std::size_t kMinLengthField = 2;            // unit id and function code

int u16_at(const std::uint8_t* p) { return p[0] << 8 | p[1]; }

RequestCheck exception(int code) { return {RequestVerdict::kException, code, -1, {}}; }

// A read of registers (FC03, FC04): address, quantity 1..125, nothing after.
RequestCheck check_read(const std::uint8_t* pdu, std::size_t n) {
  if (n != 5) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  const int quantity = u16_at(pdu + 3);
  if (quantity < 1 || quantity > MODBUS_MAX_READ_REGISTERS) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  return {};
}

// FC06: address, value, nothing after.
RequestCheck check_write_single(const std::uint8_t* pdu, std::size_t n) {
  if (n != 5) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  return {RequestVerdict::kServe, 0, u16_at(pdu + 1), {static_cast<std::uint16_t>(u16_at(pdu + 3))}};
}

// FC16: address, quantity 1..123, a byte count of twice the quantity, and
// exactly that many bytes.
RequestCheck check_write_multiple(const std::uint8_t* pdu, std::size_t n) {
  if (n < 6) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  const int quantity = u16_at(pdu + 3);
  const std::size_t bytes = pdu[5];
  if (quantity < 1 || quantity > MODBUS_MAX_WRITE_REGISTERS || bytes != 2 * static_cast<std::size_t>(quantity) ||
      n != 6 + bytes)
    return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  RequestCheck r{RequestVerdict::kServe, 0, u16_at(pdu + 1), {}};
  for (int k = 0; k < quantity; ++k) r.values.push_back(static_cast<std::uint16_t>(u16_at(pdu + 6 + 2 * k)));
  return r;
}

struct FunctionRule {
  int code;
  bool writes;
  RequestCheck (*check)(const std::uint8_t*, std::size_t);  // nullptr: refused with exception 01
};

// Every function code the map has registers for; the others (coils,
// discrete inputs, diagnostics) go to libmodbus, which answers exception 01
// or 02 itself. FC22 and FC23 write without the write policy: refused.
constexpr FunctionRule kRules[] = {
    {MODBUS_FC_READ_HOLDING_REGISTERS, false, check_read},
    {MODBUS_FC_READ_INPUT_REGISTERS, false, check_read},
    {MODBUS_FC_WRITE_SINGLE_REGISTER, true, check_write_single},
    {MODBUS_FC_WRITE_MULTIPLE_REGISTERS, true, check_write_multiple},
    {MODBUS_FC_MASK_WRITE_REGISTER, true, nullptr},
    {MODBUS_FC_WRITE_AND_READ_REGISTERS, true, nullptr},
};

}  // namespace

int mbap_frame_size(const std::uint8_t* buf, std::size_t n) {
  if (n < kMbapHeader) return 0;
  const std::size_t length = static_cast<std::size_t>(u16_at(buf + 4));
  if (u16_at(buf + 2) != 0 || length < kMinLengthField || length > kMaxLengthField) return -1;
  return static_cast<int>(kMbapHeader - 1 + length);
}

RequestCheck check_request(int unit, const std::uint8_t* pdu, std::size_t n, bool tcp) {
  if (n < 1 || n > kMaxPdu) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  for (const FunctionRule& r : kRules) {
    if (r.code != pdu[0]) continue;
    if (r.writes && unit == kBroadcast)
      return tcp ? exception(MODBUS_EXCEPTION_ILLEGAL_FUNCTION) : RequestCheck{RequestVerdict::kDrop, 0, -1, {}};
    return r.check ? r.check(pdu, n) : exception(MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
  }
  return {};
}

}  // namespace sw::app
