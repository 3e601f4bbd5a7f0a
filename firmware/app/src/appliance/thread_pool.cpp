#include "appliance/thread_pool.hpp"

#include <utility>

namespace sw::app {

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { worker(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lk(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::run(int n, const std::function<void(int)>& task) {
  if (n <= 0) return;
  if (workers_.empty() || n == 1) {
    for (int i = 0; i < n; ++i) task(i);
    return;
  }
  std::lock_guard run_lock(run_mu_);
  std::unique_lock lk(mu_);
  task_ = &task;
  next_ = 0;
  count_ = n;
  running_ = 0;
  error_ = nullptr;
  error_index_ = n;
  wake_.notify_all();
  // The caller works too.
  while (next_ < count_) {
    const int i = next_++;
    ++running_;
    lk.unlock();
    std::exception_ptr e = run_one(task, i);
    lk.lock();
    keep_error(e, i);
    --running_;
  }
  done_.wait(lk, [this] { return next_ >= count_ && running_ == 0; });
  task_ = nullptr;
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

std::exception_ptr ThreadPool::run_one(const std::function<void(int)>& task, int i) {
  try {
    task(i);
  } catch (...) {
    return std::current_exception();
  }
  return nullptr;
}

void ThreadPool::keep_error(std::exception_ptr e, int i) {
  // the lowest task's error, as a serial run would have thrown first
  if (e && i < error_index_) {
    error_ = e;
    error_index_ = i;
  }
}

void ThreadPool::worker() {
  std::unique_lock lk(mu_);
  for (;;) {
    wake_.wait(lk, [this] { return stop_ || (task_ != nullptr && next_ < count_); });
    if (stop_) return;
    const int i = next_++;
    ++running_;
    const auto* task = task_;
    lk.unlock();
    std::exception_ptr e = run_one(*task, i);
    lk.lock();
    keep_error(e, i);
    --running_;
    if (next_ >= count_ && running_ == 0) done_.notify_all();
  }
}

}  // namespace sw::app
