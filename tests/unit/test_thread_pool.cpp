// The worker pool lent to core: every task runs once, and a task's exception
// reaches the caller instead of terminating the daemon.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>

#include "appliance/thread_pool.hpp"

namespace sw::app {
namespace {

TEST(ThreadPool, RunsEveryTaskOnce) {
  ThreadPool pool(3);
  std::atomic<int> sum{0}, calls{0};
  pool.run(100, [&](int i) {
    sum += i;
    ++calls;
  });
  EXPECT_EQ(calls.load(), 100);
  EXPECT_EQ(sum.load(), 99 * 100 / 2);
}

TEST(ThreadPool, ATaskExceptionReachesTheCallerAfterTheOthersFinish) {
  ThreadPool pool(2);
  for (int round = 0; round < 20; ++round) {
    std::atomic<int> finished{0};
    try {
      pool.run(8, [&](int i) {
        if (i == 3 || i == 6) throw std::runtime_error("task " + std::to_string(i));
        ++finished;
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "task 3");  // the lowest task's, whichever thread ran it
    }
    EXPECT_EQ(finished.load(), 6);
  }
  // and the pool still works afterwards
  std::atomic<int> calls{0};
  pool.run(4, [&](int) { ++calls; });
  EXPECT_EQ(calls.load(), 4);
}

}  // namespace
}  // namespace sw::app
