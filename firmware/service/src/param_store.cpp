#include "sw/service/param_store.hpp"

#include "sw/service/files.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sw/service/error.hpp"

namespace sw::service {
namespace {

constexpr std::size_t kSlotHeader = 16;

std::uint32_t crc(const void* p, std::size_t n) {
  return static_cast<std::uint32_t>(crc32(0L, static_cast<const Bytef*>(p), static_cast<uInt>(n)));
}

[[noreturn]] void fail(const std::string& what) {
  throw ServiceError(Err::k_store_failed, what + ": " + std::strerror(errno));
}

char other(char s) { return s == 'a' ? 'b' : 'a'; }

}  // namespace

const char* to_string(SetState s) { return s == SetState::kTrial ? "trial" : "confirmed"; }

ParamStore::ParamStore(std::string dir, CutHook hook) : dir_(std::move(dir)), hook_(std::move(hook)) {}

std::string ParamStore::slot_path(char s) const { return dir_ + "/slot-" + s; }

ParamStore::Slot ParamStore::read_slot(char s) const {
  Slot out;
  const auto b = read_file(slot_path(s));
  if (!b || b->size() < kSlotHeader || std::memcmp(b->data(), "SWSL", 4) != 0) return out;
  std::uint32_t c = 0;
  std::memcpy(&c, b->data() + 12, 4);  // little-endian hosts only (x86-64, aarch64)
  if (c != crc(b->data(), 12)) return out;
  std::memcpy(&out.generation, b->data() + 4, 8);
  out.container = b->substr(kSlotHeader);
  try {
    out.set = ParamSet::from_container(out.container);
  } catch (const ServiceError&) {
    return Slot{};
  }
  out.valid = true;
  return out;
}

std::optional<ParamStore::Pointer> ParamStore::read_pointer() const {
  const auto b = read_file(dir_ + "/pointer");
  if (!b) return std::nullopt;
  const auto crc_at = b->rfind("crc ");
  if (crc_at == std::string::npos) return std::nullopt;
  std::istringstream body(b->substr(0, crc_at)), tail(b->substr(crc_at + 4));
  std::uint32_t want = 0;
  if (!(tail >> std::hex >> want) || want != crc(b->data(), crc_at)) return std::nullopt;
  std::string magic, k1, k2, k3, k4, active, state, previous;
  Pointer p;
  if (!(body >> magic >> k1 >> active >> k2 >> p.generation >> k3 >> state >> k4 >> previous)) return std::nullopt;
  if (magic != "SWPT1" || k1 != "active" || k2 != "generation" || k3 != "state" || k4 != "previous") return std::nullopt;
  if (previous != "a" && previous != "b" && previous != "-") return std::nullopt;
  if ((active != "a" && active != "b") || (state != "trial" && state != "confirmed")) return std::nullopt;
  p.active = active[0];
  p.state = state == "trial" ? SetState::kTrial : SetState::kConfirmed;
  p.previous = previous[0];
  return p;
}

void ParamStore::write_file(const std::string& path, const std::string& data, const char* what) {
  const std::string step = what;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot open " + path);
  cut((step + ".open").c_str());
  // In two halves, so that a cut inside a write can be tried too.
  const std::size_t half = data.size() / 2;
  for (auto [from, n, name] : {std::tuple{std::size_t{0}, half, ".write_half"},
                               std::tuple{half, data.size() - half, ".write"}}) {
    std::size_t done = 0;
    while (done < n) {
      const ssize_t w = ::write(fd, data.data() + from + done, n - done);
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) {
        ::close(fd);
        fail("cannot write " + path);
      }
      done += static_cast<std::size_t>(w);
    }
    cut((step + name).c_str());
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("cannot fsync " + path);
  }
  ::close(fd);
  cut((step + ".fsync").c_str());
}

void ParamStore::write_pointer(const Pointer& p) {
  std::ostringstream s;
  s << "SWPT1\nactive " << p.active << "\ngeneration " << p.generation << "\nstate " << to_string(p.state)
    << "\nprevious " << p.previous << "\n";
  std::string text = s.str();
  char tail[32];
  std::snprintf(tail, sizeof tail, "crc %08x\n", crc(text.data(), text.size()));
  text += tail;
  const std::string tmp = dir_ + "/pointer.new";
  write_file(tmp, text, "pointer");
  if (std::rename(tmp.c_str(), (dir_ + "/pointer").c_str()) != 0) fail("cannot rename the pointer");
  cut("pointer.rename");
  const int d = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (d < 0) fail("cannot open " + dir_);
  const int rc = ::fsync(d);
  ::close(d);
  if (rc != 0) fail("cannot fsync " + dir_);
  cut("dir.fsync");
  ptr_ = p;
}

// A set rolled back from is emptied, so that a later damaged pointer cannot
// bring it back as "the newest valid set".
void ParamStore::retire(char s) { write_file(slot_path(s), "", "retire"); }

void ParamStore::load(const Pointer& p, const Slot& active) {
  ptr_ = p;
  st_.has_set = true;
  st_.set = active.set;
  st_.slot = p.active;
  st_.state = p.state;
  st_.generation = p.generation;
  st_.has_previous = false;
  st_.previous_id.clear();
  if (p.previous != '-') {
    const Slot prev = read_slot(p.previous);
    st_.has_previous = prev.valid;
    if (prev.valid) {
      st_.previous_id = prev.set.id;
      st_.previous = prev.set;
    }
  }
}

StoreStatus ParamStore::open() {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw ServiceError(Err::k_store_failed, "cannot create " + dir_ + ": " + ec.message());
  st_ = StoreStatus{};
  const Slot a = read_slot('a'), b = read_slot('b');
  auto slot = [&](char s) -> const Slot& { return s == 'a' ? a : b; };
  const auto p = read_pointer();
  if (p && slot(p->active).valid) {
    if (p->state == SetState::kTrial) {
      const Slot& prev = slot(p->previous == '-' ? other(p->active) : p->previous);
      if (prev.valid && p->previous != '-') {
        st_.recovery = "rolled back: set '" + slot(p->active).set.id + "' was on trial and never confirmed";
        st_.abandoned_id = slot(p->active).set.id;
        const std::string note = st_.recovery, gone = st_.abandoned_id;
        Pointer q{p->previous, p->generation + 1, SetState::kConfirmed, '-'};
        write_pointer(q);
        retire(p->active);
        load(q, prev);
        st_.recovery = note;
        st_.abandoned_id = gone;
        return st_;
      }
      // No previous set to go back to: the trial set is all there is.
    }
    load(*p, slot(p->active));
    return st_;
  }
  // The pointer is missing or damaged, or names a damaged slot.
  const Slot* best = nullptr;
  char best_s = 'a';
  for (char s : {'a', 'b'})
    if (slot(s).valid && (!best || slot(s).generation > best->generation)) {
      best = &slot(s);
      best_s = s;
    }
  if (!best) return st_;  // an empty store
  std::string note;
  if (p) {
    note = "slot " + std::string(1, p->active) + " damaged: fell back to set '" + best->set.id + "'";
  } else {
    note = "pointer missing or damaged: the newest valid set '" + best->set.id + "' wins";
  }
  const std::uint64_t gen = std::max(best->generation, p ? p->generation : 0);
  Pointer q{best_s, gen, SetState::kConfirmed, '-'};
  write_pointer(q);
  load(q, *best);
  st_.recovery = note;
  if (p) st_.abandoned_id = "slot-" + std::string(1, p->active);
  return st_;
}

const StoreStatus& ParamStore::commit(const std::string& bytes) {
  ParamSet incoming = ParamSet::from_container(bytes);  // throws invalid_set
  if (st_.has_set && st_.state == SetState::kTrial)
    throw ServiceError(Err::k_busy, "the set in force ('" + st_.set.id + "') is on trial: confirm or roll back first");
  const char target = st_.has_set ? other(ptr_.active) : 'a';
  const std::uint64_t gen = ptr_.generation + 1;
  std::string file(kSlotHeader, '\0');
  std::memcpy(file.data(), "SWSL", 4);
  std::memcpy(file.data() + 4, &gen, 8);
  const std::uint32_t c = crc(file.data(), 12);
  std::memcpy(file.data() + 12, &c, 4);
  file += bytes;
  write_file(slot_path(target), file, "slot");
  const Slot back = read_slot(target);
  if (!back.valid || back.container != bytes) {
    errno = EIO;
    fail("read-back of slot " + std::string(1, target) + " differs from what was written");
  }
  cut("slot.verified");
  const bool first = !st_.has_set;
  Pointer q{target, gen, first ? SetState::kConfirmed : SetState::kTrial, first ? '-' : ptr_.active};
  write_pointer(q);
  load(q, back);
  return st_;
}

const StoreStatus& ParamStore::confirm() {
  if (!st_.has_set || st_.state == SetState::kConfirmed)
    throw ServiceError(Err::k_nothing_to_confirm, "the set in force is already confirmed");
  Pointer q = ptr_;
  q.state = SetState::kConfirmed;
  write_pointer(q);
  st_.state = SetState::kConfirmed;
  return st_;
}

const StoreStatus& ParamStore::rollback() {
  if (!st_.has_set || !st_.has_previous)
    throw ServiceError(Err::k_nothing_to_confirm, "there is no previous set to roll back to");
  const Slot prev = read_slot(ptr_.previous);
  if (!prev.valid) throw ServiceError(Err::k_nothing_to_confirm, "the previous set is damaged");
  const std::string gone = st_.set.id;
  const char gone_slot = ptr_.active;
  Pointer q{ptr_.previous, ptr_.generation + 1, SetState::kConfirmed, '-'};
  write_pointer(q);
  retire(gone_slot);
  load(q, prev);
  st_.abandoned_id = gone;
  return st_;
}

std::string ParamStore::active_bytes() const {
  if (!st_.has_set) return {};
  return read_slot(ptr_.active).container;
}

}  // namespace sw::service
