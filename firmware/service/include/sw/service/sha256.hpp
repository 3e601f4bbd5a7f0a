#pragma once
// SHA-256 (FIPS 180-4) and HMAC-SHA-256 (RFC 2104) through OpenSSL, and
// random bytes from its CSPRNG.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace sw::service {

using Digest = std::array<std::uint8_t, 32>;

[[nodiscard]] Digest sha256(const void* data, std::size_t n);
[[nodiscard]] inline Digest sha256(std::string_view s) { return sha256(s.data(), s.size()); }
[[nodiscard]] Digest hmac_sha256(std::string_view key, std::string_view data);
// Throws std::runtime_error when the generator cannot be seeded.
[[nodiscard]] std::string random_bytes(std::size_t n);
[[nodiscard]] std::string hex(const Digest& d);
[[nodiscard]] std::string hex(const void* data, std::size_t n);

// Incremental hashing, for uploads that arrive in pieces.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* data, std::size_t n);
  [[nodiscard]] Digest final();

 private:
  void* ctx_;
};

}  // namespace sw::service
