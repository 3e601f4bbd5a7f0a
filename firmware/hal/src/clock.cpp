#include "sw/hal/clock.hpp"

#include <time.h>

namespace sw::hal {
namespace {

class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  }
  void sleep_ns(std::int64_t ns) override {
    if (ns <= 0) return;
    timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, &ts) != 0) {
    }
  }
};

}  // namespace

std::unique_ptr<Clock> make_clock(std::string_view spec) {
  if (spec == "monotonic") return std::make_unique<MonotonicClock>();
  if (spec == "sim") return std::make_unique<SimClock>();
  return nullptr;
}

}  // namespace sw::hal
