#include "sw/service/audit_anchor.hpp"

#include <functional>
#include <nlohmann/json.hpp>

#include "sw/service/sha256.hpp"

namespace sw::service {
namespace {
using json = nlohmann::json;
using std::to_string;

std::string said(bool sealed) { return sealed ? "sealed" : "unsealed"; }

}  // namespace

std::string encode_anchor(const AuditAnchor& a, std::string_view key) {
  const std::string body = json{{"seq", a.seq},
                                {"hash", a.hash},
                                {"audit_counter", a.audit_counter},
                                {"sealed", a.sealed},
                                {"seal_set", a.seal_set},
                                {"mac_from", a.mac_from},
                                {"broken", a.broken},
                                {"broken_why", a.broken_why},
                                {"acknowledged_seq", a.acknowledged_seq},
                                {"config", a.config}}
                               .dump();
  return body + "\t" + hex(hmac_sha256(key, body)) + "\n";
}

std::optional<AuditAnchor> decode_anchor(const std::string& bytes, std::string_view key, std::string* why) {
  const std::size_t tab = bytes.find('\t');
  if (tab == std::string::npos || bytes.size() < tab + 66 || bytes[tab + 65] != '\n') {
    *why = "the anchor is not whole";
    return std::nullopt;
  }
  const std::string body = bytes.substr(0, tab);
  if (bytes.substr(tab + 1, 64) != hex(hmac_sha256(key, body))) {
    *why = "the anchor is not authenticated by the device key (edited)";
    return std::nullopt;
  }
  try {
    const json j = json::parse(body);
    AuditAnchor a;
    a.seq = j.at("seq").get<std::uint64_t>();
    a.hash = j.at("hash").get<std::string>();
    a.audit_counter = j.at("audit_counter").get<std::uint64_t>();
    a.sealed = j.at("sealed").get<bool>();
    a.seal_set = j.at("seal_set").get<bool>();
    a.mac_from = j.at("mac_from").get<std::uint64_t>();
    a.broken = j.at("broken").get<bool>();
    a.broken_why = j.at("broken_why").get<std::string>();
    a.acknowledged_seq = j.at("acknowledged_seq").get<std::uint64_t>();
    a.config = j.at("config").get<std::map<std::string, std::string>>();
    return a;
  } catch (const json::exception& e) {
    *why = std::string("the anchor is not readable: ") + e.what();
    return std::nullopt;
  }
}

// The checks in order; the first that finds something names it.
std::string audit_disagreement(const AuditAnchor& a, const TrailFound& f) {
  const LogCheck& c = f.log;
  const std::function<std::string()> checks[] = {
      [&]() -> std::string {
        return !f.log_exists && a.seq > 0 ? "the event log is missing (its anchor is at seq " + to_string(a.seq) + ")" : "";
      },
      [&]() -> std::string {
        return c.tail_seq < a.seq ? "the event log ends at seq " + to_string(c.tail_seq) + ", its anchor is at seq " +
                                        to_string(a.seq) + ": entries were removed"
                                  : "";
      },
      [&]() -> std::string {
        return a.seq > 0 && c.hash_at != a.hash
                   ? "the entry at seq " + to_string(a.seq) + " is not the one anchored: the log was rewritten"
                   : "";
      },
      [&]() -> std::string {
        if (c.last_bad_seq <= a.acknowledged_seq) return "";  // none, or damage already seen and cleared
        return c.first_bad_seq > a.acknowledged_seq ? c.problem
                                                    : "the log is damaged again at seq " + to_string(c.last_bad_seq);
      },
      [&]() -> std::string {
        // Only toward unsealed: the file is written before the anchor when
        // sealing and after it when unsealing, so a power cut between the
        // two leaves the file the more sealed of the two.
        return f.seal_file_sealed && !*f.seal_file_sealed && a.sealed
                   ? "the seal file says " + said(*f.seal_file_sealed) + ", the anchor " + said(a.sealed)
                   : "";
      },
  };
  for (const auto& check : checks)
    if (std::string why = check(); !why.empty()) return why;
  return {};
}

}  // namespace sw::service
