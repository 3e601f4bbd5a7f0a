#pragma once
// The daemon's worker threads, lent to core through the Executor interface.
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "sw/core/util/executor.hpp"

namespace sw::app {

class ThreadPool final : public core::Executor {
 public:
  // `threads` workers in all, the calling thread counted as one.
  explicit ThreadPool(int threads);
  ~ThreadPool() override;
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  [[nodiscard]] int concurrency() const override { return static_cast<int>(workers_.size()) + 1; }
  // When tasks throw, the others still finish and the exception of the
  // lowest-numbered one is rethrown here, as a serial run would throw it.
  void run(int n, const std::function<void(int)>& task) override;

 private:
  void worker();
  static std::exception_ptr run_one(const std::function<void(int)>& task, int i);
  void keep_error(std::exception_ptr e, int i);  // under mu_
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* task_ = nullptr;
  int next_ = 0, count_ = 0, running_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  int error_index_ = 0;
  std::mutex run_mu_;  // one run() at a time
};

}  // namespace sw::app
