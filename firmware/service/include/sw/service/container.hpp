#pragma once
// The parameter-set file: a versioned container around the settings.
//
//   0  magic "SWPS"            4 bytes
//   4  container version       u16 LE (1)
//   6  schema version          u16 LE
//   8  payload length          u32 LE
//  12  SHA-256                 32 bytes, over the id field and the payload
//  44  id                      48 bytes, printable ASCII, NUL padded
//  92  payload                 UTF-8 JSON: {"settings": {key: value, ...}}
//
// The id is inside the hash so that a flipped bit there is caught too.
#include <cstdint>
#include <string>
#include <vector>

#include "sw/service/sha256.hpp"

namespace sw::service {

inline constexpr std::size_t kContainerHeader = 92;
inline constexpr std::size_t kIdBytes = 48;
inline constexpr std::uint16_t kContainerVersion = 1;
inline constexpr std::size_t kMaxSetBytes = 16u << 20;

struct ContainerFile {
  std::string id;
  int schema_version = 0;
  std::string payload;
  Digest sha256{};  // as stored (checked by decode)
};

// Throws ServiceError(invalid_set) when the id is not printable ASCII or too long.
[[nodiscard]] std::string encode_container(const std::string& id, int schema_version, const std::string& payload);

// Checks magic, version, length and hash; throws ServiceError(invalid_set)
// with the reason. The schema version is returned as stored: whether it is
// known is the schema's decision (ParamSet::from_container).
[[nodiscard]] ContainerFile decode_container(const std::string& bytes);

}  // namespace sw::service
