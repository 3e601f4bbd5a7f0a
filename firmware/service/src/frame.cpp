#include "sw/service/frame.hpp"

#include <zlib.h>

namespace sw::service {
namespace {

std::uint32_t crc(const Bytes& b, std::size_t n) {
  return static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(b.data()), static_cast<uInt>(n)));
}

}  // namespace

Bytes cobs_encode(const Bytes& in) {
  Bytes out;
  out.reserve(in.size() + in.size() / 254 + 2);
  std::size_t code_at = 0;
  out.push_back('\0');
  std::uint8_t code = 1;
  for (char c : in) {
    if (c != '\0') {
      out.push_back(c);
      ++code;
    }
    if (c == '\0' || code == 0xff) {
      out[code_at] = static_cast<char>(code);
      code_at = out.size();
      out.push_back('\0');
      code = 1;
    }
  }
  out[code_at] = static_cast<char>(code);
  return out;
}

std::optional<Bytes> cobs_decode(const Bytes& in) {
  Bytes out;
  out.reserve(in.size());
  std::size_t i = 0;
  while (i < in.size()) {
    const auto code = static_cast<std::uint8_t>(in[i]);
    if (code == 0) return std::nullopt;
    if (i + code > in.size()) return std::nullopt;
    for (std::size_t k = 1; k < code; ++k) {
      if (in[i + k] == '\0') return std::nullopt;
      out.push_back(in[i + k]);
    }
    i += code;
    if (code != 0xff && i < in.size()) out.push_back('\0');
  }
  return out;
}

Bytes encode_frame(const Frame& f) {
  Bytes raw;
  raw.reserve(kHeaderBytes + f.payload.size() + kCrcBytes);
  raw.push_back(static_cast<char>(f.version));
  raw.push_back(static_cast<char>(f.type));
  raw.push_back(static_cast<char>(f.flags));
  raw.push_back('\0');
  raw.push_back(static_cast<char>(f.request_id & 0xff));
  raw.push_back(static_cast<char>(f.request_id >> 8));
  raw += f.payload;
  const std::uint32_t c = crc(raw, raw.size());
  for (int i = 0; i < 4; ++i) raw.push_back(static_cast<char>((c >> (8 * i)) & 0xff));
  Bytes out = cobs_encode(raw);
  out.push_back('\0');
  return out;
}

const char* to_string(FrameError e) {
  static const char* k[] = {"none", "invalid COBS encoding", "frame too short", "CRC mismatch", "frame too long"};
  return k[static_cast<int>(e)];
}

std::optional<Frame> decode_frame(const Bytes& enc, FrameError* why) {
  auto fail = [&](FrameError e) -> std::optional<Frame> {
    if (why) *why = e;
    return std::nullopt;
  };
  const auto raw = cobs_decode(enc);
  if (!raw) return fail(FrameError::kCobs);
  if (raw->size() < kHeaderBytes + kCrcBytes) return fail(FrameError::kShort);
  const std::size_t n = raw->size() - kCrcBytes;
  std::uint32_t want = 0;
  for (int i = 3; i >= 0; --i) want = (want << 8) | static_cast<std::uint8_t>((*raw)[n + static_cast<std::size_t>(i)]);
  if (crc(*raw, n) != want) return fail(FrameError::kCrc);
  Frame f;
  f.version = static_cast<std::uint8_t>((*raw)[0]);
  f.type = static_cast<std::uint8_t>((*raw)[1]);
  f.flags = static_cast<std::uint8_t>((*raw)[2]);
  f.request_id = static_cast<std::uint16_t>(static_cast<std::uint8_t>((*raw)[4]) | (static_cast<std::uint8_t>((*raw)[5]) << 8));
  f.payload = raw->substr(kHeaderBytes, n - kHeaderBytes);
  if (why) *why = FrameError::kNone;
  return f;
}

FrameReader::FrameReader(std::size_t max_frame) : max_(max_frame) {}

std::vector<Frame> FrameReader::feed(const Bytes& data) {
  std::vector<Frame> out;
  for (char c : data) {
    if (c != '\0') {
      if (buf_.size() < max_) {
        buf_.push_back(c);
      } else {
        overflow_ = true;
      }
      continue;
    }
    if (overflow_) {
      ++dropped_;
      last_ = FrameError::kTooLong;
    } else if (!buf_.empty()) {
      FrameError e = FrameError::kNone;
      if (auto f = decode_frame(buf_, &e)) {
        out.push_back(std::move(*f));
      } else {
        ++dropped_;
        last_ = e;
      }
    }
    buf_.clear();
    overflow_ = false;
  }
  return out;
}

}  // namespace sw::service
