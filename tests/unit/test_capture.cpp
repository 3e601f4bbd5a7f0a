// The capture cycle against scripted cameras on a simulated clock.
#include <gtest/gtest.h>

#include <deque>

#include "appliance/capture.hpp"
#include "appliance/params_apply.hpp"
#include "sw/hal/lines.hpp"

namespace sw::app {
namespace {

struct Shot {
  hal::CaptureResult result = hal::CaptureResult::kOk;
  std::int64_t skew_ns = 0;
  std::uint64_t sequence = 0;  // 0: next
  std::uint8_t level = 100;
};

class ScriptedCamera final : public hal::CameraPair {
 public:
  explicit ScriptedCamera(hal::Clock& c) : clock_(c) {}
  std::deque<Shot> script;
  int armed = 0;
  bool arm() override {
    ++armed;
    return true;
  }
  hal::CaptureResult wait_pair(std::int64_t, hal::FramePair& out) override {
    Shot s = script.empty() ? Shot{} : script.front();
    if (!script.empty()) script.pop_front();
    if (s.result != hal::CaptureResult::kOk) return s.result;
    seq_ = s.sequence ? s.sequence : seq_ + 1;
    for (hal::Frame* f : {&out.left, &out.right}) {
      f->image.reset(16, 16);
      f->image.fill(s.level);
      f->sequence = seq_;
    }
    out.left.timestamp_ns = clock_.now_ns();
    out.right.timestamp_ns = clock_.now_ns() + s.skew_ns;
    return hal::CaptureResult::kOk;
  }
  [[nodiscard]] std::string describe() const override { return "scripted"; }

 private:
  hal::Clock& clock_;
  std::uint64_t seq_ = 0;
};

TEST(Capture, LedSettleTriggerPulseThenLedOffInThatOrderAndTiming) {
  hal::SimClock clock;
  hal::SimLines lines(clock);
  ScriptedCamera cam(clock);
  CaptureParams p = capture_of(service::ParamSet::defaults());
  CaptureCycle cc(cam, lines, clock, p);
  const CaptureOutcome o = cc.capture();
  ASSERT_EQ(o.fault, CaptureFault::kNone);
  const auto& e = lines.edges();
  ASSERT_EQ(e.size(), 4u);
  EXPECT_TRUE(e[0].line == hal::Line::kLed && e[0].value);
  EXPECT_TRUE(e[1].line == hal::Line::kTrigger && e[1].value);
  EXPECT_TRUE(e[2].line == hal::Line::kTrigger && !e[2].value);
  EXPECT_TRUE(e[3].line == hal::Line::kLed && !e[3].value);
  EXPECT_EQ(e[1].t_ns - e[0].t_ns, p.settle_ns);
  EXPECT_EQ(e[2].t_ns - e[1].t_ns, p.pulse_ns);
}

TEST(Capture, SkewedPairsAreDiscardedAndRetriedWithinTheBudget) {
  hal::SimClock clock;
  hal::SimLines lines(clock);
  ScriptedCamera cam(clock);
  CaptureParams p = capture_of(service::ParamSet::defaults());
  cam.script = {{hal::CaptureResult::kOk, 900'000}, {hal::CaptureResult::kOk, 50'000}};
  CaptureCycle cc(cam, lines, clock, p);
  CaptureOutcome o = cc.capture();
  EXPECT_EQ(o.fault, CaptureFault::kNone);
  EXPECT_EQ(o.attempts, 2);
  EXPECT_EQ(o.skew_discarded, 1);
  EXPECT_EQ(o.skew_ns, 50'000);
  cam.script = {{hal::CaptureResult::kOk, 900'000}, {hal::CaptureResult::kOk, 900'000}, {hal::CaptureResult::kOk, 900'000}};
  o = cc.capture();
  EXPECT_EQ(o.fault, CaptureFault::kSkew);
  EXPECT_EQ(o.attempts, p.retries + 1);  // bounded
}

TEST(Capture, TimeoutFrozenDarkAndFailingLinesAreNamed) {
  hal::SimClock clock;
  hal::SimLines lines(clock);
  ScriptedCamera cam(clock);
  CaptureCycle cc(cam, lines, clock, capture_of(service::ParamSet::defaults()));
  cam.script = {{hal::CaptureResult::kTimeout}};
  EXPECT_EQ(cc.capture().fault, CaptureFault::kTimeout);
  cam.script = {{hal::CaptureResult::kOk, 0, 7}, {hal::CaptureResult::kOk, 0, 7}};
  EXPECT_EQ(cc.capture().fault, CaptureFault::kNone);
  EXPECT_EQ(cc.capture().fault, CaptureFault::kFrozen);  // the same frame counter again
  cam.script = {{hal::CaptureResult::kOk, 0, 0, 2}};
  EXPECT_EQ(cc.capture().fault, CaptureFault::kDark);
  lines.set_fail(true);
  EXPECT_EQ(cc.capture().fault, CaptureFault::kLines);
}

TEST(Capture, LedDutyCycleIsLimitedByWaiting) {
  hal::SimClock clock;
  hal::SimLines lines(clock);
  ScriptedCamera cam(clock);
  CaptureParams p = capture_of(service::ParamSet::defaults());
  p.settle_ns = 50'000'000;  // 50 ms of light per capture
  p.led_max_duty = 0.1;
  CaptureCycle cc(cam, lines, clock, p);
  for (int k = 0; k < 20; ++k) ASSERT_EQ(cc.capture().fault, CaptureFault::kNone);
  std::int64_t on = 0;
  const auto& e = lines.edges();
  for (std::size_t i = 0; i + 1 < e.size(); ++i)
    if (e[i].line == hal::Line::kLed && e[i].value) on += e[i + 1].t_ns - e[i].t_ns;
  const double duty = static_cast<double>(on) / static_cast<double>(clock.now_ns());
  EXPECT_LE(duty, 0.1 * 1.05);  // held at the limit
  EXPECT_GT(duty, 0.05);        // and not far below it
}

TEST(Lines, BadSpecsAreRefusedWithAReason) {
  hal::SimClock clock;
  std::string err;
  EXPECT_NE(hal::make_lines("sim", clock, err), nullptr);
  EXPECT_EQ(hal::make_lines("parport", clock, err), nullptr);
  EXPECT_NE(err.find("unknown lines backend"), std::string::npos);
  err.clear();
  EXPECT_EQ(hal::make_lines("gpiod:gpiochip0:trigger=5", clock, err), nullptr);
  EXPECT_FALSE(err.empty());
  err.clear();
  EXPECT_EQ(hal::make_lines("gpiod:no-such-chip:trigger=5,led=6", clock, err), nullptr);
  EXPECT_NE(err.find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace sw::app
