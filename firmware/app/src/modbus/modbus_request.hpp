#pragma once
// What the Modbus server makes of a request before libmodbus answers it:
// the checks libmodbus does not make, on the request's own bytes.
//
// libmodbus reads a write's values where the quantity field says they are,
// whatever the byte count and the frame's length; it stores FC22 (mask
// write) and FC23 (read/write) straight into the map; it takes a write to
// unit 0. So, before it sees a request: a frame whose length, byte count
// and quantity disagree is answered with exception 03 and acts on nothing;
// FC22 and FC23 with exception 01 (they would bypass the write policy); a
// write to unit 0 (the broadcast address) with exception 01 on TCP and no
// answer on RTU (a broadcast is never answered). Modbus Application Protocol
// V1.1b3, sections 4.1 (PDU of at most 253 bytes), 6.6 and 6.12 (FC06,
// FC16: quantity 1..123, byte count 2 x quantity), 6.3/6.4 (FC03/FC04:
// quantity 1..125); Modbus Messaging on TCP/IP V1.0b, 3.1.3 (MBAP header:
// protocol 0, a length of unit id plus PDU).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sw::app {

inline constexpr std::size_t kMbapHeader = 7;   // transaction, protocol, length (2 each), unit
inline constexpr std::size_t kMaxPdu = 253;     // function code and data
inline constexpr std::size_t kMaxTcpAdu = kMbapHeader + kMaxPdu;  // 260

// The size of the Modbus TCP frame that starts `buf` (n bytes so far):
// 0 while its header is incomplete, -1 when the header cannot start a frame
// (protocol id not 0, or a length outside 2 .. 254), else the whole frame's
// size (6 + the length field).
[[nodiscard]] int mbap_frame_size(const std::uint8_t* buf, std::size_t n);

enum class RequestVerdict {
  kServe,      // libmodbus answers it (reads; writes after `writes` is taken)
  kException,  // answer exception `code`, act on nothing
  kDrop,       // answer nothing (a broadcast on RTU)
};

struct RequestCheck {
  RequestVerdict verdict = RequestVerdict::kServe;
  int code = 0;                        // the exception, for kException
  int address = -1;                    // a holding-register write: its first address
  std::vector<std::uint16_t> values;   // and its values, in order
};

// The request of unit `unit` whose PDU (function code first) is `pdu`,
// `n` bytes. `tcp` tells how a broadcast write is refused.
[[nodiscard]] RequestCheck check_request(int unit, const std::uint8_t* pdu, std::size_t n, bool tcp);

}  // namespace sw::app
