#pragma once
// How core runs work in parallel without owning a thread: the caller (app)
// hands in an Executor. Core splits work into tasks whose results do not
// depend on how many run at once, so any executor gives the same output.
#include <functional>

namespace sw::core {

class Executor {
 public:
  virtual ~Executor() = default;
  // How many tasks may run at the same time (>= 1).
  [[nodiscard]] virtual int concurrency() const = 0;
  // Runs task(0) .. task(n-1), returns when all are done.
  virtual void run(int n, const std::function<void(int)>& task) = 0;
};

// Runs every task on the calling thread.
class SerialExecutor final : public Executor {
 public:
  [[nodiscard]] int concurrency() const override { return 1; }
  void run(int n, const std::function<void(int)>& task) override {
    for (int i = 0; i < n; ++i) task(i);
  }
};

// Splits [0, count) into at most `parts` contiguous ranges and runs
// body(begin, end) for each through the executor.
inline void parallel_ranges(Executor& ex, int count, int parts, const std::function<void(int, int)>& body) {
  if (parts < 1) parts = 1;
  if (parts > count) parts = count < 1 ? 1 : count;
  ex.run(parts, [&](int i) {
    const int b = static_cast<int>(static_cast<long long>(count) * i / parts);
    const int e = static_cast<int>(static_cast<long long>(count) * (i + 1) / parts);
    body(b, e);
  });
}

}  // namespace sw::core
