#pragma once
// The audit trail's anchor: what the event log and the seal must agree with
// at the next start. Written after every entry, beside the parameter store,
// and authenticated with the device key, so that a log deleted, cut short or
// rewritten, or a seal file edited, shows at the next start (WELMEC 7.2:
// an event counter that never decreases; Measurement Canada's
// non-resettable event counter).
//
//   file = JSON {"seq", "hash", "audit_counter", "sealed", "seal_set", "mac_from",
//                "broken", "broken_why", "acknowledged_seq", "config"} TAB hex(HMAC) LF
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "sw/service/event_log.hpp"

namespace sw::service {

struct AuditAnchor {
  std::uint64_t seq = 0;            // the last entry written
  std::string hash;                 // its hash
  std::uint64_t audit_counter = 0;  // the counter then: it never goes below
  bool sealed = false;              // the seal state in force (the `sealed` file only mirrors it)
  bool seal_set = false;            // by a seal or unseal; until then a box is sealed when a seal key is configured
  std::uint64_t mac_from = 1;       // entries from this seq on carry the device key's MAC
  bool broken = false;              // audit_trail_broken, latched until an unseal with the key
  std::string broken_why;
  std::uint64_t acknowledged_seq = 0;  // damage of the log before this seq was seen and cleared
  std::map<std::string, std::string> config;  // the run configuration's metrological items, as last started with
};

[[nodiscard]] std::string encode_anchor(const AuditAnchor& a, std::string_view key);
// nullopt, with `why`, when the bytes are not an anchor or the key does not
// authenticate them.
[[nodiscard]] std::optional<AuditAnchor> decode_anchor(const std::string& bytes, std::string_view key, std::string* why);

// What a start finds: the log (checked with the anchor's mac_from and at =
// its seq) and the seal file (nullopt: absent) against the anchor. Empty
// when they agree; else the first disagreement, worded for the event log.
struct TrailFound {
  const LogCheck& log;
  bool log_exists;
  std::optional<bool> seal_file_sealed;
};
[[nodiscard]] std::string audit_disagreement(const AuditAnchor& a, const TrailFound& f);

}  // namespace sw::service
