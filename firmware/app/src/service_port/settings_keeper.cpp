#include "service_port/settings_keeper.hpp"

#include "param_schema_decl.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

#include "appliance/params_apply.hpp"
#include "sw/core/error.hpp"
#include "sw/core/image/pfm.hpp"
#include "sw/core/image/png_io.hpp"
#include "sw/service/files.hpp"
#include "sw/service/container.hpp"
#include "sw/service/error.hpp"

namespace sw::app {
namespace {
using service::Err;
using service::ParamSet;
using service::ServiceError;
namespace fs = std::filesystem;

// The file's bytes, empty when it cannot be read.
std::string slurp(const fs::path& p) { return service::read_file(p.string()).value_or(""); }

std::string changes(const ParamSet& a, const ParamSet& b) {
  std::string out;
  for (const auto& k : a.diff(b)) out += (out.empty() ? "" : ", ") + k;
  return out.empty() ? "no field changed" : out;
}

// A set the box makes from the one in force: its name with the store's next
// generation, e.g. "site-a+7".
std::string next_id(const std::string& from, std::uint64_t generation) {
  return (from.substr(0, from.find('+')) + "+" + std::to_string(generation + 1)).substr(0, service::kIdBytes);
}

bool equal_ct(const std::string& a, const std::string& b) {  // constant time in the length of a
  unsigned char d = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  return d == 0;
}

}  // namespace

SettingsKeeper::SettingsKeeper(KeeperConfig c)
    : c_(std::move(c)), store_(c_.data_dir + "/params"), log_(c_.log_path) {}

ParamSet SettingsKeeper::open(const ParamSet& factory) {
  std::unique_lock lk(mu_);
  fs::create_directories(c_.data_dir);
  if (fs::path(c_.log_path).has_parent_path()) fs::create_directories(fs::path(c_.log_path).parent_path());
  open_trail();  // repairs a torn tail, logs a broken chain, checks the log and the seal against the anchor
  service::StoreStatus st = store_.open();
  if (!st.recovery.empty())
    append({"param_recovery", "box", st.abandoned_id, st.set.id, st.recovery, true});
  if (!st.has_set) {
    const ParamSet p = ParamSet::from_container(factory.to_container(factory.id.empty() ? "factory" : factory.id));
    st = store_.commit(p.to_container(p.id));
    append({"param_factory", "box", "", st.set.id, "first start: the set from the configuration", true});
  }
  // An upload staged before a restart stays resumable.
  std::ifstream meta(fs::path(c_.data_dir) / "upload.meta");
  std::string sha_hex;
  if (meta >> up_.size >> sha_hex && sha_hex.size() == 64) {
    for (std::size_t i = 0; i < 32; ++i) up_.sha[i] = static_cast<std::uint8_t>(std::stoi(sha_hex.substr(2 * i, 2), nullptr, 16));
    std::error_code ec;
    const auto n = fs::file_size(fs::path(c_.data_dir) / "upload.part", ec);
    up_.active = !ec && n <= up_.size;
    up_.received = up_.active ? static_cast<std::uint32_t>(n) : 0;
  }
  return st.set;
}

Identity SettingsKeeper::identity() const {
  std::lock_guard lk(mu_);
  const auto& st = store_.status();
  return {st.set.id, service::to_string(st.state), st.set.sha256, st.generation, log_.audit_counter(), sealed_,
          anchor_.broken, anchor_.broken_why};
}

ParamSet SettingsKeeper::current() const {
  std::lock_guard lk(mu_);
  return store_.status().set;
}

bool SettingsKeeper::sealed() const {
  std::lock_guard lk(mu_);
  return sealed_;
}

void SettingsKeeper::log(const service::LogEvent& e) {
  std::lock_guard lk(mu_);
  append(e);
}

void SettingsKeeper::refuse_if_sealed(const ParamSet& next, const std::string& source, const std::string& what) {
  const ParamSet& cur = store_.status().set;
  if (!sealed_ || !next.metrological_diff(cur)) return;
  refused_locked("refused_sealed", source, what + " " + cur.id + " -> " + next.id + ": " + changes(cur, next));
  throw ServiceError(Err::k_sealed, "the box is sealed: " + changes(cur, next) + " cannot change until it is unsealed");
}

void SettingsKeeper::log_commit(const service::LogEvent& e) {
  try {
    log_.append(e);
  } catch (const std::exception& ex) {
    store_.rollback();  // no change stays in force unrecorded
    throw ServiceError(Err::k_store_failed, std::string("the event log cannot be written, so the change was undone: ") + ex.what());
  }
  write_anchor();
}

void SettingsKeeper::applied(const ParamSet& p, std::unique_lock<std::mutex>& lk) {
  lk.unlock();
  if (apply_) apply_(p);
  lk.lock();
}

ParamSet SettingsKeeper::commit_locked(const ParamSet& next_given, const std::string& source, const char* type,
                                       std::unique_lock<std::mutex>& lk) {
  const ParamSet cur = store_.status().set;
  ParamSet next_in = next_given;
  check_consistent(next_in);
  if (c_.watchdog_stall_s > 0) check_fits_watchdog(next_in, c_.watchdog_stall_s);
  // A set from the laptop carries no tare: the box keeps its own as long as
  // what the tare depends on (calibration, mount, matcher) is unchanged.
  if (next_in.s(service::key::kTareSha256).empty() && !cur.s(service::key::kTareSha256).empty() && !changes_measuring(cur, next_in)) {
    const std::string keep_id = next_in.id;
    next_in = next_in.with(service::key::kTareSha256, cur.s(service::key::kTareSha256));
    next_in.id = keep_id;
  }
  const std::string tare = next_in.s(service::key::kTareSha256);
  if (!tare.empty() && !fs::exists(tare_path(tare)))
    throw ServiceError(Err::k_invalid_set, "the set names tare " + tare.substr(0, 12) + "..., which this box does not hold: "
                                           "take a tare (Modbus command 2) after flashing a set without one");
  refuse_if_sealed(next_in, source, type);
  if (store_.status().state == service::SetState::kTrial)
    throw ServiceError(Err::k_busy, "the set in force ('" + cur.id + "') is on trial: confirm or roll back first");
  const std::string bytes = next_in.to_container(next_in.id);
  store_.commit(bytes);
  const ParamSet now = store_.status().set;
  log_commit({type, source, cur.id, now.id, changes(cur, now) + "; on trial", now.metrological_diff(cur)});
  collect_tares();
  applied(now, lk);
  return now;
}

ParamSet SettingsKeeper::store_tare(const core::Disparity& d, const core::Gray8* image, const std::string& source,
                                    const std::string& note) {
  std::unique_lock lk(mu_);
  // named by its hash, written once, durably
  const std::string bytes = core::encode_pfm(d);
  const std::string sha = service::hex(service::sha256(bytes));
  service::durable_write(tare_path(sha), bytes);
  if (image && !image->empty()) service::durable_write(tare_image_path(sha), core::encode_png_gray(*image));
  // A trial set that just measured a valid tare has proven itself.
  if (store_.status().state == service::SetState::kTrial) {
    store_.confirm();
    append({"param_confirm", "box", "", store_.status().set.id, "confirmed by a good tare", false});
  }
  const ParamSet cur = store_.status().set;
  ParamSet next = cur.with(service::key::kTareSha256, sha);
  next.id = next_id(cur.id, store_.status().generation);
  store_.commit(next.to_container(next.id));
  store_.confirm();
  const ParamSet now = store_.status().set;
  log_commit({"tare", source, cur.id, now.id, "tare " + sha.substr(0, 16) + "... stored (" + std::to_string(bytes.size()) +
                                                   " bytes)" + (note.empty() ? "" : "; " + note), true});
  collect_tares();
  applied(now, lk);
  return now;
}

ParamSet SettingsKeeper::change(const std::string& key, const nlohmann::json& value, const std::string& source) {
  std::unique_lock lk(mu_);
  const ParamSet cur = store_.status().set;
  ParamSet next = cur.with(key, value);
  // An unchanged value commits nothing and logs nothing: a client writing
  // the same density every cycle neither grows the log nor the counter.
  if (next.diff(cur).empty()) return cur;
  // A new id per change: the old one with a generation suffix.
  next.id = next_id(cur.id, store_.status().generation);
  return commit_locked(next, source, "param_change", lk);
}

ParamSet SettingsKeeper::commit_bytes(const std::string& bytes, const std::string& source) {
  std::unique_lock lk(mu_);
  ParamSet next = ParamSet::from_container(bytes);
  return commit_locked(next, source, "param_commit", lk);
}

ParamSet SettingsKeeper::confirm(const std::string& source) {
  std::unique_lock lk(mu_);
  store_.confirm();
  append({"param_confirm", source, "", store_.status().set.id, "confirmed", false});
  return store_.status().set;
}

ParamSet SettingsKeeper::rollback(const std::string& source) {
  std::unique_lock lk(mu_);
  const ParamSet cur = store_.status().set;
  // Going back is a change like any other: the seal guards it too.
  if (store_.status().has_previous) refuse_if_sealed(store_.status().previous, source, "param_rollback");
  const ParamSet now = store_.rollback().set;
  append({"param_rollback", source, cur.id, now.id, changes(cur, now), now.metrological_diff(cur)});
  applied(now, lk);
  return now;
}

void SettingsKeeper::on_good_cycle() {
  std::unique_lock lk(mu_);
  if (store_.status().state != service::SetState::kTrial) return;
  store_.confirm();
  append({"param_confirm", "box", "", store_.status().set.id, "confirmed by the first good measurement", false});
}

// The seal state is the anchor's (the next entry writes it); the file
// mirrors it for a reader, written first when sealing and last when
// unsealing, so that a power cut between leaves it the more sealed.
void SettingsKeeper::write_seal(bool s, const std::string& source) {
  const std::string file = (fs::path(c_.data_dir) / "sealed").string();
  if (s) service::durable_write(file, "sealed\n");
  sealed_ = s;
  anchor_.seal_set = true;
  append({s ? "seal" : "unseal", source, "", store_.status().set.id, s ? "sealed" : "unsealed", true});
  if (!s) service::durable_write(file, "unsealed\n");
}

bool SettingsKeeper::seal(const std::string& source) {
  std::lock_guard lk(mu_);
  if (c_.seal_key_sha256.empty())
    throw ServiceError(Err::k_bad_request, "no seal key is configured (service.seal_key_sha256): the box cannot be sealed");
  // A set on trial could still roll back by itself after the seal: what an
  // inspector sealed would not be what the box then measures with.
  if (store_.status().state == service::SetState::kTrial)
    throw ServiceError(Err::k_busy, "the set in force ('" + store_.status().set.id +
                                        "') is on trial: confirm or roll it back before sealing");
  if (const std::string why = replay_refused(); !why.empty()) throw ServiceError(Err::k_bad_request, why + ": not sealed");
  write_seal(true, source);
  return true;
}

// Why this box may not be sealed with its camera (empty: it may): the replay
// camera measures recorded images, not the hopper under the box. Allowed in
// development builds only (SW_SEALED_REPLAY, the host presets).
std::string SettingsKeeper::replay_refused() const {
  const auto camera = c_.items.find("camera");
  if (SW_SEALED_REPLAY || camera == c_.items.end() || !camera->second.starts_with("replay:")) return {};
  return "the camera is the replay camera, and a sealed box measures only from its cameras";
}

bool SettingsKeeper::unseal(const std::string& key, const std::string& source) {
  std::lock_guard lk(mu_);
  const auto now = std::chrono::steady_clock::now();
  if (now < locked_until_) {
    const auto left = std::chrono::duration_cast<std::chrono::seconds>(locked_until_ - now).count() + 1;
    refused_locked("unseal_refused", source, "locked out after " + std::to_string(kUnsealTries) + " wrong keys");
    throw ServiceError(Err::k_bad_key, "unseal locked out for " + std::to_string(left) + " s after " +
                                           std::to_string(kUnsealTries) + " wrong keys");
  }
  if (c_.seal_key_sha256.empty() && !sealed_ && anchor_.broken) {  // not a box in trade: nothing to unseal, the latch clears
    clear_trail(source);
    return false;
  }
  if (c_.seal_key_sha256.empty() || !equal_ct(service::hex(service::sha256(key)), c_.seal_key_sha256)) {
    if (++wrong_keys_ >= kUnsealTries) {
      wrong_keys_ = 0;
      locked_until_ = now + kUnsealLockout;
    }
    refused_locked("unseal_refused", source, "wrong key");
    throw ServiceError(Err::k_bad_key, "wrong unseal key");
  }
  wrong_keys_ = 0;
  write_seal(false, source);
  clear_trail(source);
  return false;
}

std::uint32_t SettingsKeeper::upload_begin(std::uint32_t size, const service::Digest& sha) {
  std::lock_guard lk(mu_);
  if (size == 0 || size > service::kMaxSetBytes)
    throw ServiceError(Err::k_out_of_range, "a parameter set has 1.." + std::to_string(service::kMaxSetBytes) + " bytes");
  const fs::path part = fs::path(c_.data_dir) / "upload.part";
  if (up_.active && up_.sha == sha && up_.size == size) {
    up_.verified = false;
    return up_.received;  // resume
  }
  std::ofstream(part, std::ios::binary | std::ios::trunc).flush();
  std::ofstream(fs::path(c_.data_dir) / "upload.meta", std::ios::trunc) << size << " " << service::hex(sha) << "\n";
  up_ = {true, false, size, 0, sha};
  return 0;
}

std::uint32_t SettingsKeeper::upload_chunk(std::uint32_t offset, const std::string& data) {
  std::lock_guard lk(mu_);
  if (!up_.active) throw ServiceError(Err::k_no_upload, "no upload in progress: upload_begin first");
  if (offset != up_.received)
    throw ServiceError(Err::k_bad_offset, "expected offset " + std::to_string(up_.received) + ", got " + std::to_string(offset));
  if (static_cast<std::uint64_t>(offset) + data.size() > up_.size)
    throw ServiceError(Err::k_out_of_range, "chunk runs past the announced size");
  std::ofstream out(fs::path(c_.data_dir) / "upload.part", std::ios::binary | std::ios::app);
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
  out.flush();
  if (!out) throw ServiceError(Err::k_store_failed, "cannot write the upload to " + c_.data_dir);
  up_.received += static_cast<std::uint32_t>(data.size());
  up_.verified = false;
  return up_.received;
}

SettingsKeeper::Verified SettingsKeeper::upload_verify() {
  std::lock_guard lk(mu_);
  if (!up_.active) throw ServiceError(Err::k_no_upload, "no upload in progress");
  if (up_.received != up_.size)
    throw ServiceError(Err::k_bad_offset, "upload incomplete: " + std::to_string(up_.received) + " of " +
                                              std::to_string(up_.size) + " bytes");
  const std::string b = slurp(fs::path(c_.data_dir) / "upload.part");
  const service::Digest got = service::sha256(b);
  if (got != up_.sha) {
    up_ = {};
    fs::remove(fs::path(c_.data_dir) / "upload.meta");
    throw ServiceError(Err::k_hash_mismatch, "the upload's SHA-256 is " + service::hex(got) + ", announced " +
                                                  service::hex(up_.sha) + ": upload again");
  }
  const ParamSet p = ParamSet::from_container(b);  // invalid_set with the reason
  up_.verified = true;
  return {got, p.id, service::Schema::get().version()};
}

ParamSet SettingsKeeper::upload_commit(const std::string& source) {
  std::unique_lock lk(mu_);
  if (!up_.active || !up_.verified) throw ServiceError(Err::k_no_upload, "nothing verified to commit: upload_verify first");
  const std::string b = slurp(fs::path(c_.data_dir) / "upload.part");
  ParamSet next = ParamSet::from_container(b);
  ParamSet now = commit_locked(next, source, "param_commit", lk);
  up_ = {};
  fs::remove(fs::path(c_.data_dir) / "upload.meta");
  fs::remove(fs::path(c_.data_dir) / "upload.part");
  return now;
}

std::string SettingsKeeper::active_bytes() const {
  std::lock_guard lk(mu_);
  return store_.active_bytes();
}

std::string SettingsKeeper::log_lines(std::uint64_t from, std::size_t max_bytes) const {
  std::lock_guard lk(mu_);
  return log_.read_from(from, max_bytes);
}

std::uint64_t SettingsKeeper::log_last_seq() const {
  std::lock_guard lk(mu_);
  return log_.last_seq();
}

}  // namespace sw::app
