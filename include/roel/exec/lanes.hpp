#pragma once
/// Lanes: the threads one job may use for its own work, so that more cores than jobs help —
/// a pair's SAC updates (the twin critics) and DADS relabelling (chunks of eq. 3), an ES step's
/// rollouts, the environment copies of a collection.
///
/// Determinism by construction. `for_each_task(count, task)` calls task(i, lane) once for every
/// i in [0, count), each on some lane. A task writes only outputs of its own (slot i) and
/// computes them the same way whichever lane runs it (lane-indexed scratch only, never lane-
/// dependent arithmetic); the caller combines the slots in index order afterwards. What a job
/// computes therefore does not depend on how many lanes it got: the same seed gives the same bits
/// on 1 lane or 28, which the tests check. Work is never split by lane count (no "one chunk per
/// thread"), only into fixed tasks that lanes share.
///
/// Lanes are ambient, like an OpenMP team or a TBB arena: the executor that runs a job installs
/// a `LanePool` for the thread running it (`LaneScope`), and code deep inside a learner asks
/// for it with `for_each_task` instead of a pool being threaded through every signature. Without
/// a scope — or inside a task, or with one lane — tasks run inline on the calling thread, in
/// index order. Executors decide the lane count (ThreadExecutor: its workers divided among the
/// jobs of a batch; MpiExecutor: `lanes_per_rank`). Linear algebra inside a task stays
/// single-threaded: the lanes are the only threads a job adds.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace roel::exec {

/// A fixed team of `lanes` − 1 helper threads; the thread calling `run` is lane 0.
class LanePool {
 public:
  explicit LanePool(std::size_t lanes) {
    lanes = std::max<std::size_t>(1, lanes);
    for (std::size_t l = 1; l < lanes; ++l) helpers_.emplace_back([this, l] { help(l); });
  }
  LanePool(const LanePool&) = delete;
  LanePool& operator=(const LanePool&) = delete;
  ~LanePool() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (auto& t : helpers_) t.join();
  }

  std::size_t size() const noexcept { return helpers_.size() + 1; }

  /// task(i, lane) for every i in [0, count), spread over the lanes; returns when all are done.
  /// The exception of the lowest failing index is rethrown (whichever lane met it first). Nothing
  /// is allocated per call: the hot paths call this several times per SAC update.
  void run(std::size_t count, const std::function<void(std::size_t, std::size_t)>& task) {
    if (count == 0) return;
    {
      std::lock_guard lock(mutex_);
      task_ = &task;
      count_ = count;
      next_.store(0, std::memory_order_relaxed);
      busy_ = helpers_.size();
      error_ = nullptr;
      error_index_ = count;
      ++generation_;
    }
    wake_.notify_all();
    drain(0);
    std::exception_ptr error;
    {
      std::unique_lock lock(mutex_);
      done_.wait(lock, [&] { return busy_ == 0; });
      task_ = nullptr;
      error = std::exchange(error_, nullptr);
    }
    if (error) std::rethrow_exception(error);
  }

 private:
  void drain(std::size_t lane) {
    for (std::size_t i = next_.fetch_add(1); i < count_; i = next_.fetch_add(1)) {
      try {
        (*task_)(i, lane);
      } catch (...) {
        std::lock_guard lock(mutex_);
        if (i < error_index_) {
          error_index_ = i;
          error_ = std::current_exception();
        }
      }
    }
  }
  void help(std::size_t lane) {
    std::size_t seen = 0;
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
        if (stopping_) return;
        seen = generation_;
      }
      drain(lane);
      {
        std::lock_guard lock(mutex_);
        if (--busy_ == 0) done_.notify_all();
      }
    }
  }

  std::vector<std::thread> helpers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(std::size_t, std::size_t)>* task_ = nullptr;
  std::size_t count_ = 0, busy_ = 0, generation_ = 0, error_index_ = 0;
  std::exception_ptr error_;
  std::atomic<std::size_t> next_{0};
  bool stopping_ = false;
};

namespace detail {
inline LanePool*& current_lane_pool() noexcept {
  thread_local LanePool* pool = nullptr;
  return pool;
}
}  // namespace detail

/// Installs `pool` (null: none) as the calling thread's lanes until the scope ends.
class LaneScope {
 public:
  explicit LaneScope(LanePool* pool) noexcept : previous_(detail::current_lane_pool()) {
    detail::current_lane_pool() = pool;
  }
  LaneScope(const LaneScope&) = delete;
  LaneScope& operator=(const LaneScope&) = delete;
  ~LaneScope() { detail::current_lane_pool() = previous_; }

 private:
  LanePool* previous_;
};

/// How many lanes the calling thread's job has (1 without a scope). For sizing lane-indexed
/// scratch: `for_each_task` passes lane < lane_count().
inline std::size_t lane_count() noexcept {
  const LanePool* pool = detail::current_lane_pool();
  return pool == nullptr ? 1 : pool->size();
}

/// task(i, lane) for i in [0, count) on the current job's lanes (see the file comment for the
/// contract that keeps results independent of the lane count). Inline, in order, with one lane.
template <class Task>
void for_each_task(std::size_t count, Task&& task) {
  LanePool* pool = detail::current_lane_pool();
  if (pool == nullptr || pool->size() == 1 || count <= 1) {
    for (std::size_t i = 0; i < count; ++i) task(i, std::size_t(0));
    return;
  }
  // Inside the tasks this thread has no lanes: nested calls run inline instead of re-entering.
  LaneScope inner(nullptr);
  pool->run(count, [&task](std::size_t i, std::size_t lane) { task(i, lane); });
}

}  // namespace roel::exec
