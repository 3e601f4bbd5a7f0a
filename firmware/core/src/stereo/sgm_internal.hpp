#pragma once
// State shared by the per-target sweep loop of sgm.cpp.
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "kernels.hpp"
#include "sw/core/stereo/sgm.hpp"

namespace sw::core::detail {

// One path's entries for one image row, laid out like the row's windows:
// pixel x's values start at (offset[x] - offset[0]) + kEntryPad * (x + 1),
// with kEntryPad lanes of +inf in front of each entry and after the last, so
// a neighbour's window can be read at small shifts with plain loads.
struct PathRow {
  std::vector<std::uint16_t> buf;
  std::vector<std::uint16_t> min;  // per pixel: min over the entry
  std::vector<std::uint32_t> eoff; // per pixel: where its values start in buf
  int y = -1;
  PathRow(int width, std::size_t max_row) : buf(max_row + kern::kEntryPad * (static_cast<std::size_t>(width) + 2)),
                                            min(static_cast<std::size_t>(width)),
                                            eoff(static_cast<std::size_t>(width)) {}
  std::uint16_t* entry(int x) { return buf.data() + eoff[static_cast<std::size_t>(x)]; }
  // Takes row y. Pads are not reset here: the sweep writes the pads on both
  // sides of an entry together with its values (set_pads), so stale values
  // of an earlier row's layout are never read.
  void start(const DisparityWindows& win, int row) {
    y = row;
    const std::size_t i0 = win.index(0, row), row0 = win.start(i0);
    for (int x = 0; x < win.width; ++x)
      eoff[static_cast<std::size_t>(x)] = static_cast<std::uint32_t>(win.start(i0 + static_cast<std::size_t>(x)) - row0) +
                                          kern::kEntryPad * static_cast<std::uint32_t>(x + 1);
  }
  static void set_pads(std::uint16_t* values, int w) {
    std::fill_n(values - kern::kEntryPad, kern::kEntryPad, kern::kInf);
    std::fill_n(values + w, kern::kEntryPad, kern::kInf);
  }
};

struct Step {
  int dx, dy;  // predecessor offset
};
// Forward sweep: predecessors left, up-left, up, up-right; the backward
// sweep mirrors them. With 4 paths only the horizontal and vertical ones.
inline constexpr std::array<Step, 4> kForward8{{{-1, 0}, {-1, -1}, {0, -1}, {1, -1}}};
inline constexpr std::array<Step, 2> kForward4{{{-1, 0}, {0, -1}}};

// Rows whose sums are complete, waiting for their winners. The row's
// winners depend only on its sums, so the output does not depend on who
// selects them, and the queue gives them to whoever has time: a worker
// beyond the two sweeps, a sweep that has finished, or, while both sweep,
// the one that is ahead. A thread the host slows down then only sweeps, and
// the other selects for both.
class SelectQueue {
 public:
  explicit SelectQueue(int rows) : rows_left_{rows, rows} { rows_.reserve(static_cast<std::size_t>(rows)); }
  void push(int y) {
    const std::lock_guard lk(mu_);
    rows_.push_back(y);
  }
  bool pop(int& y) {
    const std::lock_guard lk(mu_);
    if (head_ == rows_.size()) return false;
    y = rows_[head_++];
    return true;
  }
  void sweep_started() { started_.fetch_add(1, std::memory_order_acq_rel); }
  void sweep_done() { done_.fetch_add(1, std::memory_order_acq_rel); }
  // Sweep k (0 forward, 1 backward) has finished a row. Should it select
  // one now? Not while another thread drains the queue, nor while it is
  // behind the other sweep; yes when it sweeps alone (a serial executor).
  bool row_swept_and_select(int k) {
    const int mine = rows_left_[k].fetch_sub(1, std::memory_order_acq_rel) - 1;
    if (draining_.load(std::memory_order_acquire) > 0) return false;
    const int other = rows_left_[1 - k].load(std::memory_order_acquire);
    const bool other_running = other > 0 && started_.load(std::memory_order_acquire) == 2;
    return !other_running || mine <= other;
  }
  // Selects queued rows while a sweep is running elsewhere and may queue
  // more. The last sweep to end finds every row nobody selected yet in the
  // queue, so leaving early (a serial executor, a late worker) loses nothing.
  template <class Select>
  void drain(Select&& select) {
    draining_.fetch_add(1, std::memory_order_acq_rel);
    for (int y;;) {
      if (pop(y)) {
        select(y);
      } else if (started_.load(std::memory_order_acquire) > done_.load(std::memory_order_acquire)) {
        std::this_thread::yield();
      } else {
        break;
      }
    }
    draining_.fetch_sub(1, std::memory_order_acq_rel);
  }

 private:
  std::mutex mu_;
  std::vector<int> rows_;
  std::size_t head_ = 0;
  std::atomic<int> started_{0}, done_{0}, draining_{0};
  std::atomic<int> rows_left_[2];
};

// The two sweeps meet in the middle: for each row, the sweep that finishes
// it first stores its path sums in the volume; the second adds its own in
// and queues the row for selection. Sums are exact integers, so the result
// does not depend on which sweep came first.
struct SweepContext {
  const Gray8* left;
  const CensusImage* cl;
  const CensusImage* cr;
  const DisparityWindows* win;
  const SgmParams* p;
  // P2 by intensity step g = I(p) - I(predecessor), at index g + 255: both
  // signs in the table, because a branch on the sign of a step on textured
  // images is mispredicted half the time (it cost a third of the sweep).
  std::array<std::uint16_t, 511> p2_of_step;
  // Indexed by the step itself, -255..255.
  [[nodiscard]] const std::uint16_t* p2_by_step() const { return p2_of_step.data() + 255; }
  std::uint16_t* volume;                 // first sweep's sums, by window offset
  std::vector<std::atomic<std::uint8_t>>* claimed;  // per row: some sweep has reached it
  std::vector<std::atomic<std::uint8_t>>* stored;   // per row: first sweep's sums are in the volume
  SelectQueue* queue;
  Disparity* out;
  // The table as a formula, for the byte sweep's vectors (P2Formula).
  kern::P2Formula p2_formula;
  // The byte sweep's costs (SgmParams::shared_costs; else null), in
  // headroom bytes laid out like the volume: the first sweep to reach a
  // row stores them, the second reads them once costs_ready is set (a
  // second that arrives before that, where the sweeps meet, computes its
  // own).
  std::uint8_t* costs = nullptr;
  std::vector<std::atomic<std::uint8_t>>* costs_ready = nullptr;
};

// Lanes [begin, end) of pixel (x, window lo, width w) that are real
// candidates: inside [min_disp, max_disp] and seen by the right camera.
inline void valid_lanes(int min_disp, int max_disp, int x, int lo, int w, int& begin, int& end) {
  begin = std::max(0, min_disp - lo);
  end = std::min({w, max_disp - lo + 1, x - lo + 1});
  if (end < begin) end = begin;
}

// Whether every lane of a window w wide is a candidate, i.e. whether
// valid_lanes would give [0, w): min_disp <= lo and
// lo + w - 1 <= min(max_disp, x).
inline bool all_lanes_valid(int min_disp, int max_disp, int x, int lo, int w) {
  return lo >= min_disp && lo + (w - 1) <= std::min(max_disp, x);
}

// The slot layout of a level: its windows' common width in lanes if that
// is one of the slot sweep's (8, 16, 32 or 48), else 0. 8 is every finer
// level's with the default WindowParams; 32 or 48 the coarsest level's
// usual widths: a range of 0..255 scaled by 1/8 is 0..31 (matcher.cpp),
// 0..383 is 0..47.
inline constexpr int kSlotWidths[] = {8, 16, 32, 48};
inline int slot_width(const DisparityWindows& win) {
  for (const int w : kSlotWidths)
    if (win.uniform_width == w) return w;
  return 0;
}

// The sweep for levels whose windows all have one of the slot widths
// (slot_sweep.cpp); the same sums and winners as the general one, with less
// per-pixel bookkeeping.
void slot_sweep(const SweepContext& c, int dir);
// Its widths 32 and 48 (slot_sweep_coarse.cpp), called by slot_sweep.
void slot_sweep_coarse(const SweepContext& c, int dir);

// The 8-bit sweep (byte_sweep.cpp) for the levels byte_paths_apply
// admits; it gives the slot sweep's bits.
void byte_sweep(const SweepContext& c, int dir);

}  // namespace sw::core::detail
