#pragma once
// Custody of the box's settings: the parameter store, the event log, the
// seal and an upload in progress, behind one lock. The service port and the
// Modbus handler both change settings only through here, so every change is
// checked against the seal and logged the same way.
#include <chrono>
#include <cstdint>
#include <map>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

#include "sw/core/image/plane.hpp"
#include "sw/service/audit_anchor.hpp"
#include "sw/service/event_log.hpp"
#include "sw/service/param_set.hpp"
#include "sw/service/param_store.hpp"

namespace sw::app {

// One entry a minute at most for refusals of one type from one source.
inline constexpr std::chrono::seconds kRefusalWindow{60};
// Unseal guessing: after this many wrong keys in a row every unseal is
// refused, the key unchecked, for kUnsealLockout (an 8-character key of
// letters and digits then takes centuries to guess; the lockout ends with
// a restart too, which only the service port or power can cause).
inline constexpr int kUnsealTries = 5;
inline constexpr std::chrono::seconds kUnsealLockout{300};

struct KeeperConfig {
  std::string data_dir;          // DIR/params (slots), DIR/upload.*, DIR/sealed
  std::string log_path;          // the event log; outside params/ so a factory reset keeps it
  std::string seal_key_sha256;   // hex; empty: the box cannot be sealed
  std::map<std::string, std::string> items;  // the configuration's metrological items (metrological_items)
  double watchdog_stall_s = 0;   // a set whose capture could outlast its share of this is refused; 0: not checked
};

// open() on a sealed box whose configuration's metrological items differ
// from those it last started with: the start is refused, the items named
// (and logged, config_refused). Unsealed, the change is logged and taken.
struct SealedConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Identity {
  std::string set_id, set_state;
  service::Digest set_sha256{};
  std::uint64_t generation = 0, audit_counter = 0;
  bool sealed = false;
  bool audit_trail_broken = false;  // latched until an unseal with the key
  std::string audit_trail_why;
};

class SettingsKeeper {
 public:
  // Called (under no lock of the keeper) with each set that comes into force.
  using Apply = std::function<void(const service::ParamSet&)>;

  explicit SettingsKeeper(KeeperConfig c);
  // Opens log and store; an empty store gets `factory` (confirmed, logged).
  // Throws ServiceError(store_failed) / std::runtime_error when the data
  // directory cannot be used.
  service::ParamSet open(const service::ParamSet& factory);
  void on_apply(Apply a) { apply_ = std::move(a); }

  [[nodiscard]] Identity identity() const;
  [[nodiscard]] service::ParamSet current() const;

  // Each throws service::ServiceError with the protocol's code; nothing
  // changes then (the refusal itself is logged where it concerns the seal).
  service::ParamSet change(const std::string& key, const nlohmann::json& value, const std::string& source);
  service::ParamSet commit_bytes(const std::string& bytes, const std::string& source);
  service::ParamSet confirm(const std::string& source);
  service::ParamSet rollback(const std::string& source);
  void on_good_cycle();  // confirms a trial set (MCUboot's "image OK")
  bool seal(const std::string& source);
  bool unseal(const std::string& key, const std::string& source);
  [[nodiscard]] bool sealed() const;

  // Resumable upload, keyed by the SHA-256 of the whole file (SMP-style).
  std::uint32_t upload_begin(std::uint32_t size, const service::Digest& sha);
  std::uint32_t upload_chunk(std::uint32_t offset, const std::string& data);
  struct Verified {
    service::Digest sha256;
    std::string set_id;
    int schema_version;
  };
  Verified upload_verify();
  service::ParamSet upload_commit(const std::string& source);

  // The tare: stored as a file named by its SHA-256 beside the slots (made
  // durable before the set that names it is committed), the set confirmed at
  // once (the tare was just measured). Zero setting: the appliance judges a
  // sealed box's zero-setting range before it stores one.
  // `note` goes into the log entry (the zero change of a sealed box).
  // `image`, the tare's rectified left image (may be null), is stored
  // beside it for the checks that compare a view with the tare's (the
  // unmeasured area, the sharpness); it is no part of the set and not
  // metrological: without it those checks fall back or say unknown.
  service::ParamSet store_tare(const core::Disparity& d, const core::Gray8* image, const std::string& source,
                               const std::string& note = "");
  // The rectified left image stored with the set in force's tare; nullopt
  // when none was stored or the file does not decode.
  [[nodiscard]] std::optional<core::Gray8> load_tare_image() const;
  // The stored tare of the set in force; nullopt (with `why`) when the set
  // has none or its file is missing or damaged.
  std::optional<core::Disparity> load_tare(std::string* why) const;

  [[nodiscard]] std::string active_bytes() const;
  [[nodiscard]] std::string log_lines(std::uint64_t from, std::size_t max_bytes) const;
  [[nodiscard]] std::uint64_t log_last_seq() const;
  void log(const service::LogEvent& e);
  // A refused attempt: logged at once the first time, then at most once a
  // kRefusalWindow per type and source, with the count of those between
  // (a flood of refused writes grows the log by an entry a minute). Not
  // metrological: a refusal changes nothing, so the audit counter, which
  // counts changes, does not move.
  void refused(const std::string& type, const std::string& source, const std::string& details);
  ~SettingsKeeper();  // logs the refusals counted since their last entry

 private:
  service::ParamSet commit_locked(const service::ParamSet& next, const std::string& source, const char* type,
                                  std::unique_lock<std::mutex>& lk);
  void refuse_if_sealed(const service::ParamSet& next, const std::string& source, const std::string& what);
  // The entry of a commit just made; when the log cannot take it the commit
  // is rolled back and ServiceError(store_failed) thrown.
  void log_commit(const service::LogEvent& e);
  // The audit trail (settings_keeper_trail.cpp), all under mu_.
  void open_trail();
  void append(const service::LogEvent& e);  // every entry: the log, then the anchor
  void write_anchor();
  void clear_trail(const std::string& source);
  void check_items(bool first, bool was_sealed);
  [[nodiscard]] std::string replay_refused() const;
  [[nodiscard]] std::string key_path() const;
  [[nodiscard]] std::string anchor_path() const;
  void refused_locked(const std::string& type, const std::string& source, const std::string& details);
  void write_seal(bool sealed, const std::string& source);
  void applied(const service::ParamSet& p, std::unique_lock<std::mutex>& lk);
  [[nodiscard]] std::string tare_path(const std::string& sha) const;
  [[nodiscard]] std::string tare_image_path(const std::string& sha) const;
  void collect_tares();

  KeeperConfig c_;
  mutable std::mutex mu_;
  service::ParamStore store_;
  service::EventLog log_;
  bool sealed_ = false;
  Apply apply_;
  struct Tally {
    std::chrono::steady_clock::time_point logged;
    std::uint64_t unlogged = 0;
    std::string last;  // the details of the last one not logged
  };
  std::map<std::pair<std::string, std::string>, Tally> refusals_;  // by type and source
  std::string key_;               // the device key: the log's MACs and the anchor's
  service::AuditAnchor anchor_;
  int wrong_keys_ = 0;  // in a row
  std::chrono::steady_clock::time_point locked_until_{};
  struct Upload {
    bool active = false, verified = false;
    std::uint32_t size = 0, received = 0;
    service::Digest sha{};
  } up_;
};

}  // namespace sw::app
