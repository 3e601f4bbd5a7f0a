// The disparity engine as a whole: invariants that must hold on real data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

#include "draws.hpp"
#include "sw/core/error.hpp"
#include "sw/core/image/pfm.hpp"
#include "sw/core/image/png_io.hpp"
#include "sw/core/simd/targets.hpp"
#include "sw/core/stereo/matcher.hpp"
#include "sw/core/stereo/postprocess.hpp"
#include "appliance/thread_pool.hpp"

namespace sw::core {
namespace {

// Both census windows in Release; the 5x5 alone under the sanitizers for
// the slot and byte sweeps' bit-equality cases (each took about a minute
// and a half there with both; the sweeps lay out their memory alike for
// both windows). SharedCostsGiveTheSameBits keeps both everywhere: the
// 9x7's census and cost rows run under the sanitizers there.
std::vector<CensusWindow> census_windows() { return test::draws({CensusWindow::k5x5, CensusWindow::k9x7}); }

const std::string kData = SW_TEST_DATA;
constexpr float kInf = std::numeric_limits<float>::infinity();

struct Pair {
  Gray8 l, r;
};
Pair load(const std::string& scene) {
  return {read_png_gray(kData + "/middlebury/" + scene + "/left.png"),
          read_png_gray(kData + "/middlebury/" + scene + "/right.png")};
}

bool same_bits(const Disparity& a, const Disparity& b) {
  if (a.width() != b.width() || a.height() != b.height()) return false;
  for (int y = 0; y < a.height(); ++y)
    if (std::memcmp(a.row(y), b.row(y), sizeof(float) * static_cast<std::size_t>(a.width())) != 0) return false;
  return true;
}

MatcherParams cones_params() {
  MatcherParams p;
  p.max_disp = 63;
  return p;
}

// Rows and sweeps are split across threads; integer sums cannot saturate,
// so any thread count gives the same bits.
// Claims three workers but runs the tasks one after another, last first:
// the backward sweep then reaches every row first, the forward sweep
// completes and selects them all, and the extra selector task finds no
// sweep running. Whoever selects a row, the map must not change.
class ReversedSerialExecutor final : public Executor {
 public:
  [[nodiscard]] int concurrency() const override { return 3; }
  void run(int n, const std::function<void(int)>& task) override {
    for (int i = n - 1; i >= 0; --i) task(i);
  }
};

TEST(Matcher, ResultDoesNotDependOnThreadCount) {
  const Pair c = load("cones");
  SerialExecutor serial;
  const MatchResult ref = match(c.l, c.r, cones_params(), serial);
  for (int t : {2, 3, 4}) {
    app::ThreadPool pool(t);
    EXPECT_TRUE(same_bits(match(c.l, c.r, cones_params(), pool).disp, ref.disp)) << t << " threads";
  }
  ReversedSerialExecutor reversed;
  EXPECT_TRUE(same_bits(match(c.l, c.r, cones_params(), reversed).disp, ref.disp)) << "tasks last first";
}

// The thin-structure recovery works by tiles, split over the workers: the
// same map on any, and it changes something on cones (its thin sticks).
TEST(Matcher, RecoveryDoesNotDependOnThreadCount) {
  const Pair c = load("cones");
  MatcherParams p = cones_params();
  p.recover.enabled = true;
  SerialExecutor serial;
  const MatchResult ref = match(c.l, c.r, p, serial);
  EXPECT_GT(ref.recovered, 0);
  for (int t : {2, 3}) {
    app::ThreadPool pool(t);
    const MatchResult m = match(c.l, c.r, p, pool);
    EXPECT_TRUE(same_bits(m.disp, ref.disp)) << t << " threads";
    EXPECT_EQ(m.recovered, ref.recovered);
  }
  ReversedSerialExecutor reversed;
  EXPECT_TRUE(same_bits(match(c.l, c.r, p, reversed).disp, ref.disp)) << "tasks last first";
}

// The recovery judges on the 5x5 census, which the full-resolution level
// hands over; a matcher on the 9x7 computes the 5x5 for it, and a 9x7 census
// handed to the recovery itself is refused.
TEST(Matcher, RecoveryJudgesOnTheFiveByFiveCensusWhateverTheMatcherUses) {
  const Pair c = load("cones");
  MatcherParams p = cones_params();
  p.recover.enabled = true;
  p.sgm.census = CensusWindow::k9x7;
  SerialExecutor serial;
  EXPECT_GT(match(c.l, c.r, p, serial).recovered, 0);
  Disparity d(c.l.width(), c.l.height());
  try {
    (void)recover_thin_structures(census(c.l, CensusWindow::k9x7), census(c.r, CensusWindow::k9x7), 0, 63, p.recover,
                                  serial, d);
    ADD_FAILURE() << "a 9x7 census was taken";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
  }
}

// The slot sweep (levels whose windows are all 16, 32 or 48 wide) and the
// general sweep compute the same sums, so the same maps: cones to 79 (its
// coarsest level, range 0..39, through three-chunk slots, the fine one
// through one-chunk slots) and tsukuba as one level of range 0..15 (one
// chunk) and 0..31 (two), with 8 and 4 paths and both census windows.
TEST(Matcher, SlotSweepGivesTheGeneralSweepsBits) {
  app::ThreadPool pool(2);
  struct Case {
    const char* scene;
    int max_disp;
    double coarsest_width;  // lanes of the coarsest level's windows
  };
  for (const Case& k : {Case{"cones", 79, 48.0}, Case{"tsukuba", 15, 16.0}, Case{"tsukuba", 31, 32.0}}) {
    const Pair c = load(k.scene);
    for (int paths : {8, 4})
      for (CensusWindow cw : census_windows()) {
        MatcherParams p = cones_params();
        p.max_disp = k.max_disp;
        p.sgm.paths = paths;
        p.sgm.census = cw;
        const MatchResult slots = match(c.l, c.r, p, pool);
        // levels are coarsest first; the finer ones are 16 lanes wide, the
        // finest 8
        EXPECT_EQ(slots.levels[0].mean_window, k.coarsest_width) << k.scene << " " << k.max_disp;
        for (std::size_t l = 1; l < slots.levels.size(); ++l)
          EXPECT_EQ(slots.levels[l].mean_window, l + 1 == slots.levels.size() ? 8.0 : 16.0) << k.scene << " level " << l;
        p.sgm.slot_sweep = false;
        EXPECT_TRUE(same_bits(slots.disp, match(c.l, c.r, p, pool).disp))
            << k.scene << " " << k.max_disp << " paths " << paths;
      }
  }
}

// The 8-bit sweep gives the 16-bit slot sweep's bits wherever it applies:
// cones and teddy from 0 (windows past the left border have no candidate),
// cones from 20 (lanes outside the range at both ends), tsukuba (16-lane
// windows at half resolution), both census windows, 1 and 2 threads. And it
// applies exactly while the largest cost + 2 P2 stays below 255.
TEST(Matcher, ByteSweepGivesTheSlotSweepsBits) {
  app::ThreadPool pool(2);
  SerialExecutor serial;
  DisparityWindows w8, w16, w48;
  w8.uniform_width = 8;
  w16.uniform_width = 16;
  w48.uniform_width = 48;
  struct Case {
    const char* scene;
    int min_disp, max_disp;
  };
  // Under the sanitizers the offset range and the small pair: the paths, not the scenes, are what they check.
  const std::vector<Case> cases = test::kSanitized ? std::vector<Case>{{"cones", 20, 63}, {"tsukuba", 0, 15}}
                                                   : std::vector<Case>{{"cones", 0, 63}, {"teddy", 0, 63}, {"cones", 20, 63}, {"tsukuba", 0, 15}};
  for (const Case& k : cases) {
    const Pair c = load(k.scene);
    for (CensusWindow cw : census_windows()) {
      MatcherParams p = cones_params();
      p.min_disp = k.min_disp;
      p.max_disp = k.max_disp;
      p.sgm.census = cw;
      ASSERT_TRUE(byte_paths_apply(p.sgm, w8));
      ASSERT_TRUE(byte_paths_apply(p.sgm, w16));
      ASSERT_FALSE(byte_paths_apply(p.sgm, w48));
      const MatchResult bytes = match(c.l, c.r, p, pool);
      p.sgm.byte_paths = false;
      EXPECT_TRUE(same_bits(bytes.disp, match(c.l, c.r, p, serial).disp)) << k.scene << " from " << k.min_disp;
    }
  }
  SgmParams s;
  s.p2 = 111;  // 32 + 2 * 111 = 254
  EXPECT_TRUE(byte_paths_apply(s, w8));
  s.p2 = 112;
  EXPECT_FALSE(byte_paths_apply(s, w8));
  s.census = CensusWindow::k9x7;  // 64 + 2 * 95 = 254
  s.p2 = 95;
  EXPECT_TRUE(byte_paths_apply(s, w16));
  s.p2 = 96;
  EXPECT_FALSE(byte_paths_apply(s, w16));
  s.p2 = 86;
  s.paths = 4;
  EXPECT_FALSE(byte_paths_apply(s, w8));
}

// The byte sweep's second visitor of a row reads the costs the first
// stored: the same bits as each sweep computing its own, whichever sweep
// runs first (serially forward then backward, or the reverse: every second
// visit reads stored costs) and with the two meeting on two threads (where
// a row's costs may not be ready yet).
TEST(Matcher, SharedCostsGiveTheSameBits) {
  app::ThreadPool pool(2);
  SerialExecutor serial;
  ReversedSerialExecutor reversed;
  // Under the sanitizers the small pair alone (cones took 80 s of ASan's run).
  for (const char* scene : test::kSanitized ? std::vector<const char*>{"tsukuba"} : std::vector<const char*>{"cones", "tsukuba"})
    for (CensusWindow cw : {CensusWindow::k5x5, CensusWindow::k9x7}) {
      const Pair c = load(scene);
      MatcherParams p = cones_params();
      p.max_disp = std::string(scene) == "cones" ? 63 : 15;
      p.sgm.census = cw;
      p.sgm.shared_costs = false;
      const MatchResult own = match(c.l, c.r, p, pool);
      p.sgm.shared_costs = true;
      EXPECT_TRUE(same_bits(match(c.l, c.r, p, serial).disp, own.disp)) << scene << " serial";
      EXPECT_TRUE(same_bits(match(c.l, c.r, p, reversed).disp, own.disp)) << scene << " tasks last first";
      EXPECT_TRUE(same_bits(match(c.l, c.r, p, pool).disp, own.disp)) << scene << " 2 threads";
    }
}

// A workspace kept between calls (as the box keeps one) changes nothing:
// teddy cropped, then cones (a larger volume: the buffer must grow), then
// the crop again (a smaller volume in the larger buffer), each the bits of
// a call without one. Stale sums in a reused volume would show here, and a
// buffer that did not grow under the address sanitizer.
TEST(Matcher, AReusedWorkspaceGivesTheBitsOfAFreshOne) {
  app::ThreadPool pool(2);
  const Pair c = load("cones");
  const Pair t = load("teddy");
  Gray8 tl(201, 161), tr(201, 161);  // a volume under the 2 MB a large buffer is rounded to
  for (int y = 0; y < 161; ++y)
    for (int x = 0; x < 201; ++x) {
      tl.at(x, y) = t.l.at(x + 200, y + 100);
      tr.at(x, y) = t.r.at(x + 200, y + 100);
    }
  MatcherParams pt = cones_params();
  pt.max_disp = 95;
  const MatchResult cones_fresh = match(c.l, c.r, cones_params(), pool);
  const MatchResult teddy_fresh = match(tl, tr, pt, pool);
  SgmWorkspace ws;
  EXPECT_TRUE(same_bits(match(tl, tr, pt, pool, &ws).disp, teddy_fresh.disp)) << "first call";
  EXPECT_TRUE(same_bits(match(c.l, c.r, cones_params(), pool, &ws).disp, cones_fresh.disp)) << "a larger volume";
  EXPECT_TRUE(same_bits(match(tl, tr, pt, pool, &ws).disp, teddy_fresh.disp)) << "a smaller one in its buffer";
}

// The whole pipeline, not only each kernel, gives the same bits on every
// SIMD target this CPU runs (x86: AVX2, AVX3_DL; under qemu: NEON).
TEST(Matcher, EverySimdTargetGivesTheSameDisparityMap) {
  const Pair c = load(test::kSanitized ? "tsukuba" : "teddy");  // each target's kernels, on the smaller pair under ASan
  app::ThreadPool pool(2);
  const MatchResult ref = match(c.l, c.r, cones_params(), pool);
  for (auto t : simd::runnable_targets()) {
    simd::ScopedTarget force(t);
    EXPECT_TRUE(same_bits(match(c.l, c.r, cones_params(), pool).disp, ref.disp)) << simd::target_name(t);
  }
}

// Memory follows the windows, not the range: four times the range adds
// pyramid levels but leaves the full-resolution volume about the same.
TEST(Matcher, FullResolutionVolumeFollowsTheWindowsNotTheRange) {
  const Pair c = load("cones");
  SerialExecutor ex;
  MatcherParams p = cones_params();
  const MatchResult narrow = match(c.l, c.r, p, ex);
  p.max_disp = 4 * 64 - 1;
  const MatchResult wide = match(c.l, c.r, p, ex);
  const auto& fn = narrow.levels.back();
  const auto& fw = wide.levels.back();
  ASSERT_EQ(fw.width, 450);
  EXPECT_GT(wide.levels.size(), narrow.levels.size());
  EXPECT_LT(static_cast<double>(fw.volume_entries), 1.25 * static_cast<double>(fn.volume_entries));
  EXPECT_LE(fw.mean_window, 64.0);  // a full-range volume would be 256 per pixel
}

TEST(Matcher, BadInputGetsSpecificErrors) {
  SerialExecutor ex;
  const Pair c = load("cones");
  const Pair t = load("tsukuba");
  try {
    (void)match(c.l, t.r, cones_params(), ex);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kSizeMismatch);
  }
  MatcherParams p = cones_params();
  p.sgm.p2 = 100000;
  EXPECT_THROW((void)match(c.l, c.r, p, ex), Error);
  p = cones_params();
  p.min_disp = 70;
  EXPECT_THROW((void)match(c.l, c.r, p, ex), Error);
}

// Windows from a constructed coarse map, checked against the rule.
// Parents without a valid 3x3 neighbour look in their 13x13 neighbourhood:
// scanned one by one where few need it, filtered for all where many do. The
// same coarse columns in a wide map (few such parents) and a narrow one
// (many) must give the same windows there.
TEST(Windows, WideNeighbourhoodIsTheSameScannedOrFiltered) {
  auto coarse_of = [](int width) {
    Disparity c(width, 10);
    for (int y = 0; y < 10; ++y)
      for (int x = 0; x < width; ++x)  // a blind strip 4 wide, then values of (x, y) alone
        c.at(x, y) = x < 4 ? kInf : 5.0f + static_cast<float>((x * 37 + y * 101) % 400) / 10.0f;
    for (int y = 0; y < 10; ++y)
      for (int x = 16; x < width; ++x) c.at(x, y) = 30.0f;  // beyond the compared part
    return c;
  };
  WindowParams wp;
  const Disparity wide_map = coarse_of(64), narrow_map = coarse_of(16);  // 3 of 64 / 3 of 16 columns lonely
  const DisparityWindows a = windows_from_coarse(wide_map, 128, 20, 0, 200, wp);
  const DisparityWindows b = windows_from_coarse(narrow_map, 32, 20, 0, 200, wp);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 16; ++x) {  // parents 0..7: their 13x13 neighbourhoods lie in columns 0..13
      EXPECT_EQ(a.lo[a.index(x, y)], b.lo[b.index(x, y)]) << x << "," << y;
      EXPECT_EQ(a.w(a.index(x, y)), b.w(b.index(x, y))) << x << "," << y;
    }
}

TEST(Windows, FollowTheCoarseEstimateAndWidenWhereItIsMissing) {
  Disparity coarse(8, 8);
  coarse.fill(10.0f);
  coarse.at(6, 6) = kInf;                       // one invalid parent with valid neighbours
  for (int y = 0; y < 8; ++y) coarse.at(0, y) = kInf;
  for (int y = 0; y < 8; ++y) coarse.at(1, y) = kInf;  // a blind strip two wide
  WindowParams wp;
  const DisparityWindows w = windows_from_coarse(coarse, 16, 16, 0, 200, wp);
  const std::size_t mid = w.index(8, 8);
  EXPECT_LE(w.lo[mid], 20 - wp.margin);          // 2 * 10 - margin
  EXPECT_GE(w.lo[mid] + w.w(mid) - 1, 20 + wp.margin);
  EXPECT_EQ(w.w(mid), 16);
  const std::size_t hole = w.index(12, 12);      // parent (6,6) invalid, neighbours say 10
  EXPECT_LE(w.lo[hole], 20);
  EXPECT_GE(w.lo[hole] + w.w(hole), 21);
  // The blind strip takes the estimates of the wider neighbourhood.
  const std::size_t blind = w.index(0, 8);
  EXPECT_LE(w.lo[blind], 20);
  EXPECT_GE(w.lo[blind] + w.w(blind), 21);
  EXPECT_EQ(w.total(), [&] {
    std::size_t s = 0;
    for (std::size_t i = 0; i < w.units.size(); ++i) s += static_cast<std::size_t>(w.w(i));
    return s;
  }());
}

// A single grey level over the census window: all of a uniform frame, none
// of noise, the uniform half of a half-and-half frame (less the band where
// the window straddles the seam), and nothing of what `skip` leaves out.
TEST(Postprocess, FlatFractionCountsSingleGreyCensusWindows) {
  app::ThreadPool pool(2);
  const int W = 64, H = 40;
  Gray8 uniform(W, H), noise(W, H), half(W, H), skip(W, H);
  std::uint32_t state = 12345;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      state = state * 1664525u + 1013904223u;
      const auto v = static_cast<std::uint8_t>(state >> 24);
      uniform.at(x, y) = 90;
      noise.at(x, y) = v;
      half.at(x, y) = x < W / 2 ? 90 : v;
      skip.at(x, y) = x < W / 2 ? 1 : 0;
    }
  EXPECT_DOUBLE_EQ(flat_fraction(uniform, 2, 2, 0, 0, W, H, nullptr, pool), 1.0);
  EXPECT_LT(flat_fraction(noise, 2, 2, 0, 0, W, H, nullptr, pool), 0.01);
  // columns 0 .. W/2 - 3 see only the uniform half through a 5-wide window
  EXPECT_NEAR(flat_fraction(half, 2, 2, 0, 0, W, H, nullptr, pool), (W / 2 - 2) / static_cast<double>(W), 0.01);
  EXPECT_LT(flat_fraction(half, 2, 2, 0, 0, W, H, &skip, pool), 0.01);
  // a 9x7 window reaches further across the seam
  EXPECT_NEAR(flat_fraction(half, 4, 3, 0, 0, W, H, nullptr, pool), (W / 2 - 4) / static_cast<double>(W), 0.01);
  // the rectangle
  EXPECT_DOUBLE_EQ(flat_fraction(half, 2, 2, 0, 0, W / 4, H, nullptr, pool), 1.0);
}

TEST(Postprocess, SpecklesGoAndSmallEnclosedHolesAreFilledWithTheFartherSurface) {
  Disparity d(20, 10);
  d.fill(5.0f);
  for (int x = 10; x < 20; ++x)
    for (int y = 0; y < 10; ++y) d.at(x, y) = 9.0f;  // a nearer surface on the right
  d.at(3, 3) = 30.0f;                                 // a one-pixel speckle
  EXPECT_EQ(remove_speckles(d, 4, 1.0f), 1);
  EXPECT_FALSE(std::isfinite(d.at(3, 3)));
  d.at(9, 5) = kInf;                                  // a hole at the edge between the two
  d.at(10, 5) = kInf;
  for (int x = 0; x < 3; ++x) d.at(x, 0) = kInf;      // a hole touching the border
  Gray8 filled;
  EXPECT_EQ(fill_small_holes(d, 10, &filled), 3);     // (3,3), (9,5), (10,5)
  EXPECT_FLOAT_EQ(d.at(9, 5), 5.0f);                   // the farther (smaller) disparity
  EXPECT_FLOAT_EQ(d.at(10, 5), 5.0f);
  EXPECT_FLOAT_EQ(d.at(3, 3), 5.0f);
  EXPECT_FALSE(std::isfinite(d.at(1, 0)));            // open to the border: left as unknown
  EXPECT_EQ(filled.at(9, 5), 1);
  EXPECT_EQ(filled.at(5, 5), 0);
}

}  // namespace
}  // namespace sw::core
