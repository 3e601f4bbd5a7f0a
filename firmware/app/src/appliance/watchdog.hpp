#pragma once
// systemd watchdog: READY=1 at start, WATCHDOG=1 at half the interval
// systemd asks for (WatchdogSec), but only while the measuring loop shows
// progress: a loop stalled longer than the stall limit stops the pings, and
// systemd restarts the daemon. Without NOTIFY_SOCKET it does nothing.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>

namespace sw::app {

class Watchdog {
 public:
  explicit Watchdog(std::int64_t stall_ns) : stall_ns_(stall_ns) {}
  ~Watchdog() { stop(); }
  void start();  // sends READY=1
  void beat();   // the loop made progress
  void stop();   // sends STOPPING=1

 private:
  std::int64_t stall_ns_;
  std::atomic<std::int64_t> last_beat_{0};
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
};

}  // namespace sw::app
