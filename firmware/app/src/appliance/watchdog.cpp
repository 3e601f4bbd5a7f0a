#include "appliance/watchdog.hpp"

#include <systemd/sd-daemon.h>
#include <time.h>

namespace sw::app {
namespace {
std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

void Watchdog::beat() { last_beat_ = now_ns(); }

void Watchdog::start() {
  beat();
  sd_notify(0, "READY=1");
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) <= 0 || usec == 0) return;  // not asked for
  const auto period = std::chrono::microseconds(usec / 2);
  thread_ = std::thread([this, period] {
    std::unique_lock lk(mu_);
    while (!stop_) {
      if (now_ns() - last_beat_.load() < stall_ns_) sd_notify(0, "WATCHDOG=1");
      cv_.wait_for(lk, period, [this] { return stop_; });
    }
  });
}

void Watchdog::stop() {
  {
    std::lock_guard lk(mu_);
    if (stop_) return;
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  sd_notify(0, "STOPPING=1");
}

}  // namespace sw::app
