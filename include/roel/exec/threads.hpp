#pragma once
/// ThreadExecutor: a fixed pool of worker threads. `map` hands out job indices dynamically (a
/// shared counter, so long and short jobs balance) and returns results in job order. Jobs are
/// independent and draw from their own Rng streams, so the results equal SerialExecutor's.
/// When a batch has fewer jobs than workers (one pair training in POET's first iterations, a
/// few pairs on many cores), each job gets workers / jobs lanes (exec/lanes.hpp) for its own
/// tasks, so the spare cores work inside the jobs; lanes never change what a job computes.
/// Linear algebra inside a task stays single-threaded (OpenBLAS is told so when roel routes
/// products to it): the workers and their lanes are all the threads there are.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <type_traits>
#include <vector>

#include "roel/core/error.hpp"
#include "roel/exec/lanes.hpp"

#ifdef EIGEN_USE_BLAS
extern "C" void openblas_set_num_threads(int);
#endif

namespace roel::exec {

class ThreadExecutor {
 public:
  /// `threads` = 0 picks the hardware concurrency.
  explicit ThreadExecutor(std::size_t threads = 0) {
    if (threads == 0) threads = std::max<std::size_t>(1, std::thread::hardware_concurrency());
#ifdef EIGEN_USE_BLAS
    openblas_set_num_threads(1);
#endif
    for (std::size_t t = 0; t < threads; ++t) pool_.emplace_back([this] { work(); });
  }
  ThreadExecutor(const ThreadExecutor&) = delete;
  ThreadExecutor& operator=(const ThreadExecutor&) = delete;
  ~ThreadExecutor() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (auto& t : pool_) t.join();
  }

  std::size_t workers() const noexcept { return pool_.size(); }

  /// The lanes each job of a batch of `count` jobs gets: the workers shared among the jobs.
  std::size_t lanes_per_job(std::size_t count) const noexcept {
    return count == 0 ? 1 : std::max<std::size_t>(1, pool_.size() / count);
  }

  template <class F>
  auto map(std::size_t count, F&& job) -> std::vector<std::invoke_result_t<F&, std::size_t>> {
    using R = std::invoke_result_t<F&, std::size_t>;
    std::vector<std::optional<R>> slots(count);
    std::vector<std::exception_ptr> errors(count);
    if (count == 0) return {};
    std::function<void(std::size_t)> task = [&](std::size_t i) {
      try {
        slots[i].emplace(job(i));
      } catch (...) {
        errors[i] = std::current_exception();
      }
    };
    {
      std::unique_lock lock(mutex_);
      task_ = &task;
      next_.store(0);
      count_ = count;
      lanes_ = lanes_per_job(count);
      remaining_ = count;
      ++generation_;
    }
    wake_.notify_all();
    {
      // Wait until every job is done and no worker is still inside this generation, so the
      // next map cannot hand one of its indices to a worker holding this (dead) task.
      std::unique_lock lock(mutex_);
      done_.wait(lock, [&] { return remaining_ == 0 && active_ == 0; });
      task_ = nullptr;
    }
    // The first failing job in index order, whatever the scheduling: deterministic errors.
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
    std::vector<R> results;
    results.reserve(count);
    for (auto& s : slots) results.push_back(std::move(*s));
    return results;
  }

 private:
  void work() {
    std::size_t seen = 0;
    std::unique_ptr<exec::LanePool> lanes;  // this worker's lanes, rebuilt when the count changes
    for (;;) {
      std::function<void(std::size_t)>* task;
      std::size_t count, lane_count;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
        if (stopping_) return;
        seen = generation_;
        if (task_ == nullptr) continue;  // woke after that map had already finished
        task = task_;
        count = count_;
        lane_count = lanes_;
        ++active_;
      }
      if (lane_count > 1 && (!lanes || lanes->size() != lane_count))
        lanes = std::make_unique<exec::LanePool>(lane_count);
      const exec::LaneScope scope(lane_count > 1 ? lanes.get() : nullptr);
      std::size_t finished = 0;
      for (std::size_t i = next_.fetch_add(1); i < count; i = next_.fetch_add(1)) {
        (*task)(i);
        ++finished;
      }
      {
        std::lock_guard lock(mutex_);
        remaining_ -= finished;
        --active_;
        if (remaining_ == 0 && active_ == 0) done_.notify_all();
      }
    }
  }

  std::vector<std::thread> pool_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::function<void(std::size_t)>* task_ = nullptr;
  std::atomic<std::size_t> next_{0};
  std::size_t count_ = 0, remaining_ = 0, generation_ = 0, active_ = 0, lanes_ = 1;
  bool stopping_ = false;
};

}  // namespace roel::exec
