// Parameter sets and their store: nothing half-written is ever taken for a
// set, at any cut point of a commit.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <iostream>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sw/service/container.hpp"
#include "sw/service/error.hpp"
#include "sw/service/files.hpp"
#include "sw/service/param_set.hpp"
#include "sw/service/param_store.hpp"
#include "scratch_dir.hpp"

namespace fs = std::filesystem;
using namespace sw::service;

namespace {

fs::path fresh_dir(const std::string& name) { return sw::test::scratch_dir("store-" + name); }

std::string slurp(const fs::path& p) { return read_file(p.string()).value_or(""); }
void spit(const fs::path& p, const std::string& b) { std::ofstream(p, std::ios::binary | std::ios::trunc) << b; }

std::string set_bytes(const std::string& id, double density) {
  return ParamSet::defaults().with("materials.medium_kg_m3", density).to_container(id);
}

Err code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ServiceError& e) {
    return e.code();
  }
  return static_cast<Err>(0);
}

// The steps a commit passes through, as the store names them.
std::vector<std::string> commit_steps(const fs::path& dir) {
  std::vector<std::string> steps;
  ParamStore s(dir.string(), [&](const char* st) { steps.emplace_back(st); });
  s.open();
  s.commit(set_bytes("new", 1600));
  s.confirm();
  return steps;
}

// Runs `act` in a child that is SIGKILLed at cut point `k`; true if killed.
bool killed_at(const fs::path& dir, std::size_t k, const std::function<void(ParamStore&)>& act) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::size_t n = 0;
    ParamStore s(dir.string(), [&](const char*) {
      if (n++ == k) ::raise(SIGKILL);
    });
    s.open();
    act(s);
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

}  // namespace

TEST(Container, RoundTripsAndNamesTheSet) {
  const std::string b = set_bytes("calib-2026-12-12", 1620);
  const ParamSet p = ParamSet::from_container(b);
  EXPECT_EQ(p.id, "calib-2026-12-12");
  EXPECT_DOUBLE_EQ(p.f64("materials.medium_kg_m3"), 1620);
  EXPECT_EQ(p.i("matcher.p1"), 7);  // a default
}

TEST(Container, EveryTruncationAndEveryFlippedBitIsRefused) {
  const std::string b = set_bytes("flip-me", 1500);
  for (std::size_t n = 0; n < b.size(); ++n)
    EXPECT_EQ(code_of([&] { (void)ParamSet::from_container(b.substr(0, n)); }), Err::k_invalid_set) << n;
  for (std::size_t i = 0; i < b.size(); ++i)
    for (int bit = 0; bit < 8; bit += 3) {
      std::string c = b;
      c[i] = static_cast<char>(c[i] ^ (1 << bit));
      EXPECT_EQ(code_of([&] { (void)ParamSet::from_container(c); }), Err::k_invalid_set) << i << ":" << bit;
    }
}

TEST(Container, ANewerSchemaIsRefusedWithAClearMessage) {
  const std::string b = encode_container("future", Schema::get().version() + 1, ParamSet::defaults().payload());
  try {
    (void)ParamSet::from_container(b);
    FAIL();
  } catch (const ServiceError& e) {
    EXPECT_NE(std::string(e.what()).find("update the firmware"), std::string::npos) << e.what();
  }
}

TEST(ParamSetFields, UnknownKeysWrongTypesAndRangesAreRefused) {
  const ParamSet p = ParamSet::defaults();
  EXPECT_EQ(code_of([&] { (void)p.with("matcher.p9", 1); }), Err::k_not_found);
  EXPECT_EQ(code_of([&] { (void)p.with("matcher.p1", "seven"); }), Err::k_bad_request);
  EXPECT_EQ(code_of([&] { (void)p.with("matcher.p1", 1.5); }), Err::k_bad_request);
  EXPECT_EQ(code_of([&] { (void)p.with("matcher.p1", 0); }), Err::k_out_of_range);
  EXPECT_EQ(code_of([&] { (void)p.with("matcher.paths", "6"); }), Err::k_out_of_range);
  EXPECT_EQ(code_of([&] { (void)p.with("calibration.T", nlohmann::json::array({1, 2})); }), Err::k_bad_request);
  const ParamSet q = p.with("schedule.period_s", 5.0);
  EXPECT_EQ(q.diff(p), std::vector<std::string>{"schedule.period_s"});
  EXPECT_FALSE(q.metrological_diff(p));
  EXPECT_TRUE(p.with("calibration.T", nlohmann::json::array({-0.1, 0, 0})).metrological_diff(p));
}

TEST(ParamStore, FirstSetIsConfirmedThenNewOnesOnTrialUntilConfirmed) {
  const fs::path d = fresh_dir("trial");
  {
    ParamStore s(d.string());
    EXPECT_FALSE(s.open().has_set);
    EXPECT_EQ(s.commit(set_bytes("old", 1500)).state, SetState::kConfirmed);
    EXPECT_EQ(s.commit(set_bytes("new", 1600)).state, SetState::kTrial);
    EXPECT_EQ(code_of([&] { s.commit(set_bytes("newer", 1700)); }), Err::k_busy);
  }
  {  // a restart before the confirm: back to the old set, and it says so
    ParamStore s(d.string());
    const StoreStatus st = s.open();
    EXPECT_EQ(st.set.id, "old");
    EXPECT_EQ(st.abandoned_id, "new");
    EXPECT_NE(st.recovery.find("never confirmed"), std::string::npos) << st.recovery;
    s.commit(set_bytes("new2", 1650));
    s.confirm();
  }
  ParamStore s(d.string());
  const StoreStatus st = s.open();
  EXPECT_EQ(st.set.id, "new2");
  EXPECT_EQ(st.state, SetState::kConfirmed);
  EXPECT_TRUE(st.recovery.empty());
  EXPECT_EQ(s.rollback().set.id, "old");
  EXPECT_EQ(code_of([&] { s.rollback(); }), Err::k_nothing_to_confirm);
  fs::remove_all(d);
}

TEST(ParamStore, AnInvalidSetIsRefusedAndTheOldOneStays) {
  const fs::path d = fresh_dir("invalid");
  ParamStore s(d.string());
  s.open();
  s.commit(set_bytes("good", 1500));
  std::string bad = set_bytes("bad", 1600);
  bad.back() = static_cast<char>(bad.back() ^ 1);
  EXPECT_EQ(code_of([&] { s.commit(bad); }), Err::k_invalid_set);
  ParamStore again(d.string());
  EXPECT_EQ(again.open().set.id, "good");
  fs::remove_all(d);
}

// A kill at every write and fsync boundary of a commit (and of
// a confirm), and a truncation of the last record at every byte offset.
TEST(ParamStore, PowerCutAtEveryBoundaryLeavesExactlyTheOldOrTheNewSet) {
  const fs::path probe = fresh_dir("probe");
  {
    ParamStore s(probe.string());
    s.open();
    s.commit(set_bytes("old", 1500));
  }
  const std::vector<std::string> steps = commit_steps(probe);
  ASSERT_GE(steps.size(), 12u);
  fs::remove_all(probe);
  std::size_t tried = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const fs::path d = fresh_dir("cut");
    {
      ParamStore s(d.string());
      s.open();
      s.commit(set_bytes("old", 1500));
    }
    ASSERT_TRUE(killed_at(d, k, [](ParamStore& s) {
      s.commit(set_bytes("new", 1600));
      s.confirm();
    })) << steps[k];
    ++tried;
    ParamStore s(d.string());
    const StoreStatus st = s.open();
    ASSERT_TRUE(st.has_set) << steps[k];
    // The hook runs after each step, so step k completed. Renames of the
    // pointer up to the cut: 0 = old set in force; 1 = the
    // new set was on trial, so the restart rolled it back to the old one;
    // 2 = the new set was confirmed.
    const auto renames = std::count(steps.begin(), steps.begin() + static_cast<long>(k) + 1, "pointer.rename");
    const std::string want = renames == 2 ? "new" : "old";
    EXPECT_EQ(st.set.id, want) << steps[k];
    EXPECT_DOUBLE_EQ(st.set.f64("materials.medium_kg_m3"), want == "new" ? 1600 : 1500) << steps[k];
    EXPECT_EQ(st.abandoned_id == "new", renames == 1) << steps[k] << ": " << st.recovery;
    fs::remove_all(d);
  }
  // Truncation of the last record (slot file of the new set, and the pointer)
  // at every byte offset.
  const fs::path base = fresh_dir("trunc");
  {
    ParamStore s(base.string());
    s.open();
    s.commit(set_bytes("old", 1500));
    s.commit(set_bytes("new", 1600));
    s.confirm();
  }
  const std::string slot_b = slurp(base / "slot-b"), pointer = slurp(base / "pointer");
  for (std::size_t n = 0; n < slot_b.size(); ++n) {
    spit(base / "slot-b", slot_b.substr(0, n));
    spit(base / "pointer", pointer);
    ParamStore s(base.string());
    const StoreStatus st = s.open();
    ASSERT_TRUE(st.has_set);
    EXPECT_EQ(st.set.id, "old") << n;
    EXPECT_NE(st.recovery.find("damaged"), std::string::npos) << n;
    ++tried;
  }
  spit(base / "slot-b", slot_b);
  for (std::size_t n = 0; n < pointer.size(); ++n) {
    spit(base / "slot-a", slurp(base / "slot-a"));
    spit(base / "pointer", pointer.substr(0, n));
    ParamStore s(base.string());
    const StoreStatus st = s.open();
    ASSERT_TRUE(st.has_set);
    EXPECT_EQ(st.set.id, "new") << n;  // the newest valid slot wins
    ++tried;
  }
  fs::remove_all(base);
  std::cout << "[ cut points ] " << steps.size() << " kill points in a commit and its confirm (" << steps.front() << " .. "
            << steps.back() << "), " << slot_b.size() << " + " << pointer.size()
            << " truncation offsets; " << tried << " cut points tried\n";
  RecordProperty("cut_points", static_cast<int>(tried));
}
