#pragma once
// Frames of the service protocol (docs/protocol.md): COBS-encoded, ended by
// 0x00, with a 6-byte header and a CRC-32 over header and payload.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sw::service {

using Bytes = std::string;  // raw bytes

// Consistent Overhead Byte Stuffing (Cheshire & Baker, IEEE/ACM ToN 1999):
// the output has no 0x00, so 0x00 can mark the end of a frame.
[[nodiscard]] Bytes cobs_encode(const Bytes& in);
// nullopt for an invalid encoding (a 0x00 inside, a code running past the end).
[[nodiscard]] std::optional<Bytes> cobs_decode(const Bytes& in);

inline constexpr std::uint8_t kFlagResponse = 1, kFlagError = 2, kFlagUnsolicited = 4;
inline constexpr std::size_t kHeaderBytes = 6, kCrcBytes = 4;

struct Frame {
  std::uint8_t version = 1, type = 0, flags = 0;
  std::uint16_t request_id = 0;
  Bytes payload;
};

// header | payload | crc32, COBS-encoded, with the 0x00 delimiter.
[[nodiscard]] Bytes encode_frame(const Frame& f);

enum class FrameError { kNone, kCobs, kShort, kCrc, kTooLong };
[[nodiscard]] const char* to_string(FrameError e);

// A decoded frame, or why the bytes between two delimiters were not one.
// Pure: the fuzz target drives it directly.
[[nodiscard]] std::optional<Frame> decode_frame(const Bytes& between_delimiters, FrameError* why);

// Splits a byte stream at 0x00 and decodes each piece; garbage and damaged
// frames are counted and skipped, so one flipped bit costs one frame.
class FrameReader {
 public:
  explicit FrameReader(std::size_t max_frame);
  // Feeds bytes; returns the frames completed by them.
  std::vector<Frame> feed(const Bytes& data);
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }
  [[nodiscard]] FrameError last_error() const { return last_; }

 private:
  std::size_t max_;
  Bytes buf_;
  bool overflow_ = false;
  std::uint64_t dropped_ = 0;
  FrameError last_ = FrameError::kNone;
};

}  // namespace sw::service
