#pragma once
// Typed message payloads, encoded and decoded from the protocol's own
// declaration (declarations/protocol.json): fields in order, little-endian
// integers, u16-length-prefixed strings and bytes, 32-byte hashes.
#include <cstdint>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "service_decl.hpp"

namespace sw::service {

// Integers as u64, f64 as double, str/bytes/hash as bytes.
using Value = std::variant<std::uint64_t, double, std::string>;
using Fields = std::map<std::string, Value>;

struct FieldSpec {
  std::string name, t;
};
struct MessageSpec {
  int type = 0;
  std::string name;
  std::vector<FieldSpec> request, response;
};

[[nodiscard]] const MessageSpec* find_message(int type);
[[nodiscard]] const MessageSpec* find_message(const std::string& name);

// Throws ServiceError(bad_request) for a missing field, a value of the
// wrong kind, a string over 65535 bytes or a hash that is not 32 bytes.
[[nodiscard]] std::string encode_fields(const std::vector<FieldSpec>& spec, const Fields& f);
// Throws ServiceError(bad_request) when the bytes do not hold exactly the
// fields (too short, too long, a length running past the end).
[[nodiscard]] Fields decode_fields(const std::vector<FieldSpec>& spec, const std::string& payload);

// Convenience accessors; throw ServiceError(bad_request) on a missing field.
[[nodiscard]] std::uint64_t u(const Fields& f, const std::string& name);
[[nodiscard]] const std::string& s(const Fields& f, const std::string& name);
[[nodiscard]] double d(const Fields& f, const std::string& name);

}  // namespace sw::service
