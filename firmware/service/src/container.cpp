#include "sw/service/container.hpp"

#include <cstring>

#include "sw/service/error.hpp"

namespace sw::service {
namespace {

void put16(std::string& s, std::size_t at, std::uint32_t v) {
  s[at] = static_cast<char>(v & 0xff);
  s[at + 1] = static_cast<char>((v >> 8) & 0xff);
}
void put32(std::string& s, std::size_t at, std::uint32_t v) {
  put16(s, at, v & 0xffff);
  put16(s, at + 2, v >> 16);
}
std::uint32_t get(const std::string& s, std::size_t at, int n) {
  std::uint32_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<std::uint8_t>(s[at + static_cast<std::size_t>(i)]);
  return v;
}
Digest hash_of(const std::string& id_field, const std::string& payload) {
  Sha256 h;
  h.update(id_field.data(), id_field.size());
  h.update(payload.data(), payload.size());
  return h.final();
}
[[noreturn]] void bad(const std::string& why) { throw ServiceError(Err::k_invalid_set, "parameter set: " + why); }

}  // namespace

std::string encode_container(const std::string& id, int schema_version, const std::string& payload) {
  if (id.empty() || id.size() > kIdBytes) bad("id must be 1.." + std::to_string(kIdBytes) + " characters");
  for (char c : id)
    if (c < 0x21 || c > 0x7e) bad("id must be printable ASCII without spaces");
  if (payload.size() > kMaxSetBytes - kContainerHeader) bad("too large");
  std::string out(kContainerHeader, '\0');
  std::memcpy(out.data(), "SWPS", 4);
  put16(out, 4, kContainerVersion);
  put16(out, 6, static_cast<std::uint32_t>(schema_version));
  put32(out, 8, static_cast<std::uint32_t>(payload.size()));
  std::string id_field(kIdBytes, '\0');
  std::memcpy(id_field.data(), id.data(), id.size());
  const Digest d = hash_of(id_field, payload);
  std::memcpy(out.data() + 12, d.data(), d.size());
  std::memcpy(out.data() + 44, id_field.data(), kIdBytes);
  return out + payload;
}

ContainerFile decode_container(const std::string& b) {
  if (b.size() < kContainerHeader) bad("truncated: " + std::to_string(b.size()) + " bytes, the header alone has 92");
  if (std::memcmp(b.data(), "SWPS", 4) != 0) bad("not a parameter set (magic is not SWPS)");
  const auto cver = get(b, 4, 2);
  if (cver != kContainerVersion) bad("container version " + std::to_string(cver) + " unknown to this firmware");
  const auto len = get(b, 8, 4);
  if (b.size() != kContainerHeader + len)
    bad("length: header says " + std::to_string(len) + " payload bytes, file has " +
        std::to_string(b.size() - kContainerHeader) + " (truncated or padded)");
  ContainerFile f;
  f.schema_version = static_cast<int>(get(b, 6, 2));
  const std::string id_field = b.substr(44, kIdBytes);
  f.payload = b.substr(kContainerHeader);
  std::memcpy(f.sha256.data(), b.data() + 12, 32);
  if (hash_of(id_field, f.payload) != f.sha256) bad("SHA-256 mismatch (damaged)");
  f.id = id_field.substr(0, id_field.find('\0'));
  if (f.id.empty()) bad("empty id");
  return f;
}

}  // namespace sw::service
