// The keeper's audit trail: the device key, the anchor and the event log
// checked against each other at every start (sw/service/audit_anchor.hpp).
// A disagreement latches audit_trail_broken, which only an unseal with the
// key clears; the counter carries on from the anchor's, so it never goes
// down, whatever happened to the file.
#include <filesystem>
#include <limits>

#include "service_port/settings_keeper.hpp"
#include "sw/service/files.hpp"
#include "sw/service/sha256.hpp"

namespace sw::app {
namespace {
namespace fs = std::filesystem;

// 256 bits: the HMAC-SHA-256 key length RFC 2104 recommends (the hash's output).
constexpr std::size_t kKeyBytes = 32;

// The seal file mirrors the anchored state for a reader; nullopt when absent.
std::optional<bool> seal_file(const std::string& dir) {
  const auto s = service::read_file((fs::path(dir) / "sealed").string());
  if (!s) return std::nullopt;
  return s->rfind("sealed", 0) == 0;
}

}  // namespace

// Beside the log, not in the data directory: a box pointed at another data
// directory still finds the anchor that names the old one.
std::string SettingsKeeper::key_path() const { return c_.log_path + ".key"; }
std::string SettingsKeeper::anchor_path() const { return c_.log_path + ".anchor"; }

// Under mu_. Neither key nor anchor: the trail's first start (a new box, or
// one whose log predates the anchor): a key is made, entries from the next
// seq on carry its MAC.
void SettingsKeeper::open_trail() {
  const std::optional<std::string> key = service::read_file(key_path());
  const std::optional<std::string> bytes = service::read_file(anchor_path());
  const bool have_key = key && key->size() == kKeyBytes;
  std::string why;
  std::optional<service::AuditAnchor> a;
  if (have_key && bytes) a = service::decode_anchor(*bytes, *key, &why);
  else if (have_key) why = "the audit anchor is missing";
  else if (bytes) why = "the device key is missing";
  const bool first = !a && why.empty();
  if (have_key) {
    key_ = *key;
  } else {
    key_ = service::random_bytes(kKeyBytes);
    service::durable_write(key_path(), key_, 0600);
  }
  anchor_ = a.value_or(service::AuditAnchor{});
  const bool log_exists = fs::exists(c_.log_path);
  const service::LogCheck c =
      log_.open({key_, first || !a ? std::numeric_limits<std::uint64_t>::max() : anchor_.mac_from, anchor_.seq});
  const std::optional<bool> file = seal_file(c_.data_dir);
  // Sealed as the box last ran: a seal key first configured now does not
  // make this start's configuration a sealed box's change.
  const auto key_then = anchor_.config.find("seal_key");
  const bool was_sealed = a && (anchor_.seal_set ? anchor_.sealed : key_then != anchor_.config.end() && !key_then->second.empty());
  if (a) {
    if (!anchor_.seal_set) anchor_.sealed = !c_.seal_key_sha256.empty();
    sealed_ = anchor_.sealed;
    why = service::audit_disagreement(anchor_, {c, log_exists, file});
  } else if (first) {  // as before the anchor: the seal file, else sealed when a seal key is configured
    sealed_ = file.value_or(!c_.seal_key_sha256.empty());
    anchor_.seal_set = file.has_value();
    anchor_.mac_from = c.tail_seq + 1;
  } else {  // nothing authenticated to go by: sealed if either says so
    sealed_ = file.value_or(false) || !c_.seal_key_sha256.empty();
    anchor_.seal_set = file.has_value();
    anchor_.mac_from = c.tail_seq + 1;
  }
  log_.raise_audit_counter(anchor_.audit_counter);
  check_items(!a, was_sealed);
  if (const std::string replay = replay_refused(); sealed_ && !replay.empty()) {
    append({"config_refused", "box", "", "", "sealed: " + replay, false});
    throw SealedConfigError("sealed: " + replay + " (unseal to run on it)");
  }
  if (first)
    append({"audit_anchor", "box", "", "", "device key made: entries from seq " + std::to_string(anchor_.mac_from) +
                                               " on carry its MAC", false});
  if (!why.empty()) {
    anchor_.broken = true;
    anchor_.broken_why = why;
    append({"audit_trail_broken", "box", "", "", why, true});
  } else {
    write_anchor();
  }
}

// Under mu_. Every entry goes through here, so the anchor is never behind
// the log by more than the entry being written when the power went.
void SettingsKeeper::append(const service::LogEvent& e) {
  log_.append(e);
  write_anchor();
}

void SettingsKeeper::write_anchor() {
  anchor_.seq = log_.last_seq();
  anchor_.hash = log_.last_hash();
  anchor_.audit_counter = log_.audit_counter();
  anchor_.sealed = sealed_;
  try {
    service::durable_write(anchor_path(), service::encode_anchor(anchor_, key_));
  } catch (const std::exception&) {
    // the disk is full: the log is ahead of the anchor, which the next start
    // accepts (the anchored entry is still in it); the next entry tries again
  }
}

// Under mu_: the configuration's metrological items against those the box
// last started with (none anchored: taken as they are).
void SettingsKeeper::check_items(bool first, bool was_sealed) {
  std::string changed;
  for (const auto& [k, v] : c_.items)
    if (const auto it = anchor_.config.find(k); it == anchor_.config.end() || it->second != v)
      changed += (changed.empty() ? "" : ", ") + k;
  if (first || anchor_.config.empty() || changed.empty()) {
    anchor_.config = c_.items;  // written with the next entry
    return;
  }
  if (was_sealed) {
    const std::string why = "sealed: the configuration's " + changed + " differ from what the box was sealed with";
    append({"config_refused", "box", "", "", why, false});
    throw SealedConfigError(why + " (unseal to change them)");
  }
  anchor_.config = c_.items;
  append({"config_change", "box", "", "", changed + " changed in the configuration", true});
}

// Under mu_: an unseal with the key (or, with no seal key configured, any
// unseal) clears the latch; the damage before now is then known.
void SettingsKeeper::clear_trail(const std::string& source) {
  if (!anchor_.broken) return;
  const std::string why = anchor_.broken_why;
  anchor_.broken = false;
  anchor_.broken_why.clear();
  anchor_.acknowledged_seq = log_.last_seq();
  append({"audit_trail_cleared", source, "", store_.status().set.id, "was: " + why, true});
}

}  // namespace sw::app
