#pragma once
// Time as the application sees it. The real clock is CLOCK_MONOTONIC; the
// simulated one is advanced by the test, so timeouts and schedules can be
// exercised without waiting.
#include <chrono>
#include <cstdint>
#include <memory>
#include <string_view>

namespace sw::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  // Nanoseconds since an arbitrary fixed origin; never goes backwards.
  [[nodiscard]] virtual std::int64_t now_ns() const = 0;
  virtual void sleep_ns(std::int64_t ns) = 0;
};

class SimClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const override { return now_; }
  void sleep_ns(std::int64_t ns) override { now_ += ns > 0 ? ns : 0; }
  void advance_ns(std::int64_t ns) { sleep_ns(ns); }

 private:
  std::int64_t now_ = 0;
};

// "monotonic" or "sim"; returns nullptr for an unknown name.
[[nodiscard]] std::unique_ptr<Clock> make_clock(std::string_view spec);

}  // namespace sw::hal
