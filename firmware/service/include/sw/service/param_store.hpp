#pragma once
// The box's parameter store: two slots and a pointer (MCUboot's scheme on a
// file system).
//
//   DIR/slot-a, DIR/slot-b   "SWSL" | generation u64 LE | CRC-32 of those 12 bytes | container
//   DIR/pointer              text: active slot, generation, state, previous slot, CRC-32 of the lines
//
// commit(): the new set goes to the free slot (write, fsync, read back and
// verify), then a new pointer is written beside the old one, fsynced and
// renamed over it, and the directory is fsynced. A cut anywhere leaves
// either the old pointer (old set) or the new one (new set on trial).
// open(): a set still on trial means the box restarted before the set ever
// confirmed: it goes back to the previous set and says so. A damaged active
// slot falls back to the other; a damaged pointer lets the newest valid slot
// win.
#include <functional>
#include <optional>
#include <string>

#include "sw/service/param_set.hpp"

namespace sw::service {

enum class SetState { kConfirmed, kTrial };
[[nodiscard]] const char* to_string(SetState s);

struct StoreStatus {
  bool has_set = false;
  ParamSet set;
  char slot = 'a';
  SetState state = SetState::kConfirmed;
  std::uint64_t generation = 0;
  bool has_previous = false;
  std::string previous_id;
  ParamSet previous;  // valid when has_previous
  // What open() had to do, for the event log: "" when nothing happened.
  std::string recovery;      // e.g. "rolled back: trial set X never confirmed"
  std::string abandoned_id;  // the set rolled back from or found damaged
};

class ParamStore {
 public:
  // Called at every write and fsync boundary with the step's name; tests
  // kill the process there to cut the power at that point.
  using CutHook = std::function<void(const char* step)>;

  explicit ParamStore(std::string dir, CutHook hook = {});

  // Reads the store, repairing as described above. Throws ServiceError
  // (store_failed) only when the directory itself cannot be used.
  StoreStatus open();
  [[nodiscard]] const StoreStatus& status() const { return st_; }

  // Stores `bytes` (a container; decoded and checked first) as the new set
  // on trial. Throws ServiceError: invalid_set, busy (a trial set is in force:
  // confirm or roll back first), store_failed (write or read-back failed; the
  // previous set stays in force).
  const StoreStatus& commit(const std::string& bytes);
  const StoreStatus& confirm();   // nothing_to_confirm if already confirmed
  const StoreStatus& rollback();  // nothing_to_confirm if there is no previous set
  [[nodiscard]] std::string active_bytes() const;  // the container in force

 private:
  struct Pointer {
    char active = 'a';
    std::uint64_t generation = 0;
    SetState state = SetState::kConfirmed;
    char previous = '-';
  };
  struct Slot {
    bool valid = false;
    std::uint64_t generation = 0;
    std::string container;
    ParamSet set;
  };
  [[nodiscard]] std::string slot_path(char s) const;
  [[nodiscard]] Slot read_slot(char s) const;
  [[nodiscard]] std::optional<Pointer> read_pointer() const;
  void write_pointer(const Pointer& p);
  void write_file(const std::string& path, const std::string& data, const char* what);
  void cut(const char* step) const {
    if (hook_) hook_(step);
  }
  void load(const Pointer& p, const Slot& active);
  void retire(char s);

  std::string dir_;
  CutHook hook_;
  Pointer ptr_;
  StoreStatus st_;
};

}  // namespace sw::service
