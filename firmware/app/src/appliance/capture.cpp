#include "appliance/capture.hpp"

#include <cstdlib>

namespace sw::app {
namespace {
double mean_of(const core::Gray8& g) {
  double s = 0;
  for (int y = 0; y < g.height(); y += 4)
    for (int x = 0; x < g.width(); x += 4) s += g.at(x, y);
  return s / ((g.height() + 3) / 4 * ((g.width() + 3) / 4));
}
}  // namespace

void CaptureCycle::respect_duty(std::int64_t on_ns) {
  const std::int64_t now = clock_.now_ns();
  if (now - window_start_ > p_.duty_window_ns) {
    window_start_ = now;
    window_on_ns_ = 0;
  }
  // wait until this pulse keeps the LED under its duty cycle
  const double allowed = p_.led_max_duty * static_cast<double>(now - window_start_ + on_ns);
  if (static_cast<double>(window_on_ns_ + on_ns) > allowed && p_.led_max_duty > 0)
    clock_.sleep_ns(static_cast<std::int64_t>((static_cast<double>(window_on_ns_ + on_ns) - allowed) / p_.led_max_duty));
  window_on_ns_ += on_ns;
}

bool CaptureCycle::one_pair(hal::FramePair& out, hal::CaptureResult& res) {
  respect_duty(p_.settle_ns + p_.pulse_ns);
  if (!cam_.arm() || !lines_.set(hal::Line::kLed, true)) return false;
  clock_.sleep_ns(p_.settle_ns);
  const bool pulse = lines_.set(hal::Line::kTrigger, true);
  clock_.sleep_ns(p_.pulse_ns);
  const bool released = lines_.set(hal::Line::kTrigger, false);
  res = cam_.wait_pair(p_.timeout_ns, out);
  const bool off = lines_.set(hal::Line::kLed, false);
  return pulse && released && off;
}

CaptureOutcome CaptureCycle::capture() {
  CaptureOutcome o;
  for (int attempt = 0; attempt <= p_.retries; ++attempt) {
    ++o.attempts;
    hal::CaptureResult res = hal::CaptureResult::kFailed;
    if (!one_pair(o.pair, res)) {
      o.fault = CaptureFault::kLines;
      return o;
    }
    if (res != hal::CaptureResult::kOk) {
      o.fault = CaptureFault::kTimeout;
      return o;
    }
    o.skew_ns = std::llabs(o.pair.left.timestamp_ns - o.pair.right.timestamp_ns);
    if (o.skew_ns > p_.skew_limit_ns) {
      ++o.skew_discarded;
      o.fault = CaptureFault::kSkew;
      continue;  // discard the pair, try again within the budget
    }
    o.fault = CaptureFault::kNone;
    break;
  }
  if (o.fault != CaptureFault::kNone) return o;
  if (have_last_ && o.pair.left.sequence == last_sequence_) {
    o.fault = CaptureFault::kFrozen;
    return o;
  }
  have_last_ = true;
  last_sequence_ = o.pair.left.sequence;
  if (mean_of(o.pair.left.image) < p_.dark_mean || mean_of(o.pair.right.image) < p_.dark_mean) o.fault = CaptureFault::kDark;
  return o;
}

}  // namespace sw::app
