#pragma once
/// MpiExecutor: POET's jobs across processes and nodes with MPI (link roel::mpi).
///
/// Every rank runs the same program. Rank 0 (the coordinator) runs the POET loop; the other
/// ranks call `serve<Env>(template_agent)` and execute the jobs rank 0 sends them:
///
///   roel::exec::MpiExecutor executor;                  // MPI_Init_thread, MPI_Finalize at the end
///   if (!executor.is_coordinator()) { executor.serve<Env>(agent); return 0; }
///   roel::poet::POET<Env, Agent, roel::poet::PataEc, roel::exec::MpiExecutor> poet(config, encoding, agent, executor);
///
/// A job (exec/jobs.hpp) travels as data: the encoding as JSON, the terrain seed, the rng
/// streams' states and the agent's complete state as safetensors bytes (what a checkpoint
/// stores, so a remote job computes exactly what a local one does). Workers cache agent states
/// by a digest of those bytes, so PATA-EC's many cells of one agent, and a pair's training steps
/// iteration after iteration, send each agent state once; rank 0 mirrors every worker's cache and
/// decides all evictions (a byte budget per worker), so both sides always agree.
///
/// Scheduling is dynamic, largest first: jobs are ordered by cost (training steps before
/// evaluation cells), each idle worker gets the next one — among jobs of equal cost preferably
/// one whose agent it already holds, so one agent's cells gather on few workers — and rank 0
/// itself runs jobs on a second thread while its main thread serves the workers. Results come back in job order, so a
/// run equals SerialExecutor's bit for bit, on any number of ranks.
///
/// Within a rank, the job gets `lanes_per_rank` lanes (exec/lanes.hpp): ranks × lanes cores.
///
/// Failures: a job that throws on a worker is rethrown on rank 0 (the first in job order) as a
/// `roel::Error` naming the job and rank. A rank that dies makes the MPI runtime end the whole
/// job (OpenMPI's default); rank 0 then says so on stderr and exits. A rank that hangs (alive,
/// never answering) is caught by `job_timeout_seconds`: rank 0 throws, and MPI is aborted at
/// exit so the hung rank goes too. Checkpoints are written
/// atomically after each iteration by rank 0 alone and do not depend on the rank count, so the
/// run resumes from its latest checkpoint on any number of ranks.
#include <mpi.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/exec/jobs.hpp"
#include "roel/exec/lanes.hpp"
#include "roel/exec/serial.hpp"
#include "roel/io/safetensors.hpp"

#ifdef EIGEN_USE_BLAS
extern "C" void openblas_set_num_threads(int);
#endif

namespace roel::exec {

struct MpiExecutorConfig {
  /// Rank 0 also runs jobs (on a second thread) besides serving the workers; off, it only
  /// coordinates (e.g. when rank 0 shares its node with a full set of workers).
  bool coordinator_runs_jobs = true;
  /// Agent states each worker keeps (bytes of their serialized form); least recently used go
  /// first. The paper's DADS agent is 17 MB (≈ 14 MB archived, without replay): 512 MiB holds
  /// a whole population's worth per worker, 14 GiB for a node of 28 ranks.
  std::size_t worker_cache_bytes = std::size_t(512) << 20;
  /// Lanes (exec/lanes.hpp) every rank gives the job it runs: with R ranks of k cores each,
  /// launch R ranks and set k, and a pair's SAC updates, relabelling and rollouts use k cores.
  /// Results do not depend on it.
  std::size_t lanes_per_rank = 1;
  /// A worker that has not returned its job after this many seconds is taken as hung (a dead
  /// rank ends the MPI job by itself; a stuck one would not): rank 0 stops the run with an error
  /// naming the rank and the job, and the MPI job is aborted at exit. 0 waits forever.
  double job_timeout_seconds = 0;
};

namespace mpi_detail {

enum Tag : int { job_tag = 71, result_tag = 72, stop_tag = 73 };

/// Set once an MPI call failed in this process (then MPI is aborted at exit, not finalized).
inline bool& communication_failed() noexcept {
  static bool failed = false;
  return failed;
}

/// A 64-bit digest of a byte string: a word-wise SplitMix chain, ≈ 5 GB/s. Cache keys only;
/// equal bytes give equal keys and a collision among a run's few hundred states is ~2^-50.
inline std::uint64_t digest(std::string_view bytes) noexcept {
  std::uint64_t h = mix64(bytes.size());
  std::size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    std::uint64_t w;
    std::memcpy(&w, bytes.data() + i, 8);
    h = mix64(h ^ w);
  }
  std::uint64_t tail = 0;
  std::memcpy(&tail, bytes.data() + i, bytes.size() - i);
  return mix64(h ^ tail ^ 0xA5A5A5A5A5A5A5A5ull);
}

/// A message: 8-byte header length, a JSON header, then raw payload bytes (an agent state).
inline std::string pack(const nlohmann::json& header, std::string_view payload = {}) {
  const std::string text = header.dump();
  std::string out;
  out.reserve(8 + text.size() + payload.size());
  io::detail::append_u64_le(out, text.size());
  out += text;
  out.append(payload.data(), payload.size());
  return out;
}

inline std::pair<nlohmann::json, std::string_view> unpack(std::string_view bytes, const std::string& where) {
  if (bytes.size() < 8) throw Error(where + ": message shorter than its header length");
  const std::uint64_t n = io::detail::read_u64_le(reinterpret_cast<const unsigned char*>(bytes.data()));
  if (n > bytes.size() - 8) throw Error(where + ": message header length exceeds the message");
  return {nlohmann::json::parse(bytes.substr(8, n)), bytes.substr(8 + n)};
}

// Scores travel as their bit patterns: exact, and NaN-safe (JSON has no NaN).
inline std::uint64_t bits(double x) noexcept { return std::bit_cast<std::uint64_t>(x); }
inline double from_bits(std::uint64_t b) noexcept { return std::bit_cast<double>(b); }

// Streams travel in the checkpoints' form (core/rng.hpp): one serializer of Rng::State.
inline Rng rng_from_json(const nlohmann::json& j) {
  Rng rng;
  rng.set_state(rng_state_from_json(j));
  return rng;
}

template <class Agent>
std::string serialize_agent(const Agent& agent) {
  io::TensorFile file;
  agent.save(file, "agent");
  return io::serialize_safetensors(file);
}
template <class Agent>
Agent deserialize_agent(const Agent& template_agent, std::string_view bytes, const std::string& where) {
  Agent agent = template_agent;
  agent.load(io::parse_safetensors(bytes, where), "agent");
  return agent;
}

inline std::string error_text(int code) {
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  if (MPI_Error_string(code, text, &length) != MPI_SUCCESS) return "MPI error " + std::to_string(code);
  return std::string(text, static_cast<std::size_t>(length));
}

/// Sleeps between polls with a growing pause (20 µs … 1 ms): waiting ranks then leave the
/// cores to the ranks that compute, where OpenMPI's blocking calls would spin.
class Backoff {
 public:
  void reset() noexcept { pause_ = std::chrono::microseconds(20); }
  void wait() {
    std::this_thread::sleep_for(pause_);
    pause_ = std::min(pause_ * 2, std::chrono::microseconds(1000));
  }

 private:
  std::chrono::microseconds pause_{20};
};

/// The agent states one worker holds, most recently used first.
class CacheMirror {
 public:
  bool contains(std::uint64_t key) const { return entries_.count(key) != 0; }
  bool touch(std::uint64_t key) {
    const auto it = entries_.find(key);
    if (it == entries_.end()) return false;
    order_.splice(order_.begin(), order_, it->second.first);
    return true;
  }
  /// Adds `key`, first evicting least recently used entries until it fits `budget`; returns
  /// the evicted keys (the worker must drop them too).
  std::vector<std::uint64_t> insert(std::uint64_t key, std::size_t bytes, std::size_t budget) {
    std::vector<std::uint64_t> evicted;
    if (touch(key)) return evicted;
    while (!order_.empty() && total_ + bytes > budget) {
      const std::uint64_t old = order_.back();
      total_ -= entries_.at(old).second;
      entries_.erase(old);
      order_.pop_back();
      evicted.push_back(old);
    }
    order_.push_front(key);
    entries_[key] = {order_.begin(), bytes};
    total_ += bytes;
    return evicted;
  }

 private:
  std::list<std::uint64_t> order_;
  std::unordered_map<std::uint64_t, std::pair<std::list<std::uint64_t>::iterator, std::size_t>> entries_;
  std::size_t total_ = 0;
};

}  // namespace mpi_detail

class MpiExecutor {
 public:
  /// Initializes MPI unless the program already has; MPI is then finalized at exit, so several
  /// executors may be used one after the other (MPI starts only once per process).
  explicit MpiExecutor(MpiExecutorConfig config = {}) : config_(config) {
    int initialized = 0;
    MPI_Initialized(&initialized);
    if (!initialized) {
      int provided = 0;
      // Only the main thread calls MPI; rank 0's job thread never does.
      if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
        throw Error("MpiExecutor: MPI_Init_thread failed");
      std::atexit([] {
        int finalized = 0;
        MPI_Finalized(&finalized);
        if (finalized) return;
        // After a communication failure Finalize could wait for a dead rank: abort instead.
        if (mpi_detail::communication_failed()) MPI_Abort(MPI_COMM_WORLD, 1);
        MPI_Finalize();
      });
    }
    // Failures come back as codes, so rank 0 can name them instead of aborting silently.
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks_);
#ifdef EIGEN_USE_BLAS
    openblas_set_num_threads(1);
#endif
    if (rank_ == 0 && ranks_ > 1) install_termination_message();
    if (rank_ == 0) warn_if_lanes_exceed_binding();
  }
  MpiExecutor(const MpiExecutor&) = delete;
  MpiExecutor& operator=(const MpiExecutor&) = delete;
  ~MpiExecutor() {
    if (rank_ == 0 && !mpi_detail::communication_failed()) stop_workers();
  }

  int rank() const noexcept { return rank_; }
  int ranks() const noexcept { return ranks_; }
  bool is_coordinator() const noexcept { return rank_ == 0; }
  /// Jobs that run at once: the worker ranks, plus rank 0 when it runs jobs too.
  std::size_t workers() const noexcept {
    const int w = ranks_ - 1 + (config_.coordinator_runs_jobs ? 1 : 0);
    return static_cast<std::size_t>(std::max(1, w));
  }

  /// The Executor seam for closures: closures cannot cross processes, so these jobs run on this
  /// rank, in order. The POET loop sends its jobs through `run_jobs` instead.
  template <class F>
  auto map(std::size_t count, F&& job) -> std::vector<std::invoke_result_t<F&, std::size_t>> {
    return SerialExecutor{}.map(count, std::forward<F>(job));
  }

  /// Rank 0's `text` on every rank (the others' argument is ignored): for settings only rank 0
  /// can resolve, e.g. a resumed run's config, so that every rank builds the same template agent.
  /// Every rank must call it, rank 0 even when it is about to fail (send the error instead).
  std::string broadcast(std::string text) {
    std::uint64_t size = rank_ == 0 ? text.size() : 0;
    check(MPI_Bcast(&size, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD), "MPI_Bcast of a length");
    if (size > static_cast<std::uint64_t>(INT_MAX)) throw Error("MpiExecutor::broadcast: more than 2 GiB");
    text.resize(static_cast<std::size_t>(size));
    check(MPI_Bcast(text.data(), static_cast<int>(size), MPI_CHAR, 0, MPI_COMM_WORLD), "MPI_Bcast");
    return text;
  }

  /// What crossed the wire so far (rank 0's view).
  struct Statistics {
    std::size_t jobs_on_workers = 0, jobs_on_coordinator = 0;
    std::size_t agent_states_sent = 0, agent_states_reused = 0;  ///< cache misses, hits
    std::size_t bytes_sent = 0, bytes_received = 0;
  };
  const Statistics& statistics() const noexcept { return statistics_; }

  /// Runs POET jobs across the ranks (rank 0 only), results in job order.
  template <class Env, class Agent>
  std::vector<PoetJobResult<Agent>> run_jobs(std::vector<PoetJob<Env, Agent>>& jobs) {
    if (rank_ != 0)
      throw Error("MpiExecutor::run_jobs: called on rank " + std::to_string(rank_) +
                  ", expected rank 0 (the other ranks call serve)");
    const std::size_t n = jobs.size();
    std::vector<PoetJobResult<Agent>> results(n);
    std::vector<std::exception_ptr> errors(n);
    Queue queue(n, [&](std::size_t i) { return jobs[i].cost(); });
    const bool local = config_.coordinator_runs_jobs || ranks_ == 1;
    std::atomic<std::size_t> local_count{0};
    std::thread runner;
    if (local)
      runner = std::thread([&] {
        std::unique_ptr<exec::LanePool> lanes;
        if (config_.lanes_per_rank > 1) lanes = std::make_unique<exec::LanePool>(config_.lanes_per_rank);
        const exec::LaneScope scope(lanes.get());
        for (auto i = queue.take([](std::size_t) { return false; }); i;
             i = queue.take([](std::size_t) { return false; })) {
          try {
            results[*i] = run_poet_job(jobs[*i]);
          } catch (...) {
            errors[*i] = std::current_exception();
          }
          ++local_count;
        }
      });
    try {
      serve_workers(jobs, queue, results, errors);
    } catch (...) {
      queue.close();  // the job thread finishes its current job and stops
      if (runner.joinable()) runner.join();
      throw;
    }
    if (runner.joinable()) runner.join();
    statistics_.jobs_on_coordinator += local_count.load();
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
    return results;
  }

  /// Executes jobs from rank 0 until it stops the workers (ranks ≠ 0). `template_agent` must be
  /// configured as rank 0's agents are (same program, same settings): states load into copies.
  template <EvolvableEnvironment Env, class Agent>
  requires Learner<Agent, Env>
  void serve(const Agent& template_agent) {
    if (rank_ == 0) throw Error("MpiExecutor::serve: called on rank 0, which runs the POET loop");
    using Encoding = typename Env::Encoding;
    std::unordered_map<std::uint64_t, Agent> cache;
    std::unique_ptr<exec::LanePool> lanes;
    if (config_.lanes_per_rank > 1) lanes = std::make_unique<exec::LanePool>(config_.lanes_per_rank);
    const exec::LaneScope scope(lanes.get());
    mpi_detail::Backoff backoff;
    std::string buffer;
    const std::string where = "MpiExecutor rank " + std::to_string(rank_);
    for (;;) {
      MPI_Status status;
      int flag = 0;
      check(MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status), "MPI_Iprobe from rank 0");
      if (!flag) {
        backoff.wait();
        continue;
      }
      backoff.reset();
      receive(status, buffer);
      if (status.MPI_TAG == mpi_detail::stop_tag) return;
      const auto [header, payload] = mpi_detail::unpack(buffer, where);
      nlohmann::json reply{{"index", header.at("index")}};
      std::string trained_bytes;
      try {
        for (const auto& key : header.at("evict")) cache.erase(key.get<std::uint64_t>());
        const std::uint64_t key = header.at("agent").get<std::uint64_t>();
        if (!payload.empty())
          cache.insert_or_assign(key, mpi_detail::deserialize_agent(template_agent, payload, where));
        const auto it = cache.find(key);
        if (it == cache.end()) throw Error(where + ": agent state " + std::to_string(key) + " is not cached here");
        PoetJob<Env, Agent> job{&it->second,
                                nullptr,
                                Encoding::from_json(header.at("encoding").get<std::string>()),
                                header.at("terrain_seed").get<std::uint64_t>(),
                                header.at("training_steps").get<int>(),
                                mpi_detail::rng_from_json(header.at("training")),
                                mpi_detail::rng_from_json(header.at("evaluation"))};
        const auto start = std::chrono::steady_clock::now();
        PoetJobResult<Agent> result = run_poet_job(job);
        reply["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        reply["score"] = mpi_detail::bits(result.score);
        if (result.trained) {
          trained_bytes = mpi_detail::serialize_agent(*result.trained);
          // A pair's trained agent is the one its next jobs use: keep it (rank 0 mirrors this).
          if (header.at("keep_trained").get<bool>())
            cache.insert_or_assign(mpi_detail::digest(trained_bytes), std::move(*result.trained));
        }
      } catch (const std::exception& e) {
        reply["error"] = e.what();
        trained_bytes.clear();
      }
      const std::string message = mpi_detail::pack(reply, trained_bytes);
      send(message, 0, mpi_detail::result_tag, "the result of job " + header.at("index").dump());
    }
  }

  /// Tells every worker to return from `serve` (rank 0; the destructor does it too).
  void stop_workers() {
    if (rank_ != 0 || stopped_) return;
    stopped_ = true;
    for (int w = 1; w < ranks_; ++w) MPI_Send(nullptr, 0, MPI_BYTE, w, mpi_detail::stop_tag, MPI_COMM_WORLD);
  }

 private:
  /// The jobs not yet started, largest first (ties in job order), shared by rank 0's main thread
  /// (dispatching to workers) and its job thread.
  class Queue {
   public:
    template <class Cost>
    Queue(std::size_t n, Cost cost) : taken_(n, false) {
      order_.resize(n);
      costs_.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        order_[i] = i;
        costs_[i] = cost(i);
      }
      std::stable_sort(order_.begin(), order_.end(),
                       [&](std::size_t a, std::size_t b) { return costs_[a] > costs_[b]; });
    }
    /// The first job left, or among the jobs of its cost the first one that `preferred` accepts.
    template <class Preferred>
    std::optional<std::size_t> take(Preferred preferred) {
      std::lock_guard lock(mutex_);
      while (head_ < order_.size() && taken_[head_]) ++head_;
      if (head_ >= order_.size()) return std::nullopt;
      std::size_t pick = head_;
      const std::int64_t cost = costs_[order_[head_]];
      for (std::size_t p = head_; p < order_.size() && costs_[order_[p]] == cost; ++p)
        if (!taken_[p] && preferred(order_[p])) {
          pick = p;
          break;
        }
      taken_[pick] = true;
      return order_[pick];
    }
    void close() {
      std::lock_guard lock(mutex_);
      head_ = order_.size();
    }

   private:
    std::mutex mutex_;
    std::vector<std::size_t> order_;
    std::vector<std::int64_t> costs_;
    std::vector<bool> taken_;
    std::size_t head_ = 0;
  };

  template <class Env, class Agent>
  void serve_workers(std::vector<PoetJob<Env, Agent>>& jobs, Queue& queue, std::vector<PoetJobResult<Agent>>& results,
                     std::vector<std::exception_ptr>& errors) {
    const std::size_t n = jobs.size();
    if (ranks_ == 1) return;
    if (caches_.size() != static_cast<std::size_t>(ranks_)) {
      caches_.assign(static_cast<std::size_t>(ranks_), {});
      pending_evictions_.assign(static_cast<std::size_t>(ranks_), {});
    }
    // Each agent is serialized once per batch, on first use.
    struct State {
      std::string bytes;
      std::uint64_t key;
    };
    std::unordered_map<const Agent*, State> states;
    auto state_of = [&](const Agent* agent) -> const State& {
      auto it = states.find(agent);
      if (it == states.end()) {
        std::string bytes = mpi_detail::serialize_agent(*agent);
        const std::uint64_t key = mpi_detail::digest(bytes);
        it = states.emplace(agent, State{std::move(bytes), key}).first;
      }
      return it->second;
    };
    std::vector<std::size_t> running(static_cast<std::size_t>(ranks_), n);  // job index per worker
    std::vector<std::chrono::steady_clock::time_point> started(static_cast<std::size_t>(ranks_));
    std::size_t outstanding = 0;
    auto dispatch = [&](int worker) {
      auto& cache = caches_[static_cast<std::size_t>(worker)];
      // Among the largest jobs left, one whose agent this worker already holds, if any.
      const auto next = queue.take([&](std::size_t j) {
        const auto it = states.find(jobs[j].agent);
        return it != states.end() && cache.contains(it->second.key);
      });
      if (!next) return;
      const std::size_t i = *next;
      const auto& job = jobs[i];
      const State& state = state_of(job.agent);
      auto& evict = pending_evictions_[static_cast<std::size_t>(worker)];
      std::string_view payload;
      if (cache.touch(state.key)) {
        ++statistics_.agent_states_reused;
      } else {
        const auto evicted = cache.insert(state.key, state.bytes.size(), config_.worker_cache_bytes);
        evict.insert(evict.end(), evicted.begin(), evicted.end());
        payload = state.bytes;
        ++statistics_.agent_states_sent;
      }
      const nlohmann::json header{{"index", i},
                                  {"agent", state.key},
                                  {"evict", evict},
                                  {"encoding", job.encoding.to_json()},
                                  {"terrain_seed", job.terrain_seed},
                                  {"training_steps", job.training_steps},
                                  {"keep_trained", job.trained_in_place != nullptr},
                                  {"training", roel::to_json(job.training.state())},
                                  {"evaluation", roel::to_json(job.evaluation.state())}};
      evict.clear();
      const std::string message = mpi_detail::pack(header, payload);
      send(message, worker, mpi_detail::job_tag, "job " + std::to_string(i));
      statistics_.bytes_sent += message.size();
      running[static_cast<std::size_t>(worker)] = i;
      started[static_cast<std::size_t>(worker)] = std::chrono::steady_clock::now();
      ++outstanding;
      ++statistics_.jobs_on_workers;
    };
    for (int w = 1; w < ranks_; ++w) dispatch(w);
    mpi_detail::Backoff backoff;
    std::string buffer;
    while (outstanding > 0) {
      MPI_Status status;
      int flag = 0;
      check(MPI_Iprobe(MPI_ANY_SOURCE, mpi_detail::result_tag, MPI_COMM_WORLD, &flag, &status), "MPI_Iprobe");
      if (!flag) {
        if (config_.job_timeout_seconds > 0) check_hung_workers(running, started, n, jobs);
        backoff.wait();
        continue;
      }
      backoff.reset();
      const int worker = status.MPI_SOURCE;
      receive(status, buffer);
      statistics_.bytes_received += buffer.size();
      --outstanding;
      const std::string where = "MpiExecutor: the result from rank " + std::to_string(worker);
      const auto [header, payload] = mpi_detail::unpack(buffer, where);
      const std::size_t i = header.at("index").get<std::size_t>();
      if (i >= n || running[static_cast<std::size_t>(worker)] != i)
        throw Error(where + ": job index " + std::to_string(i) + " was not sent to it");
      running[static_cast<std::size_t>(worker)] = n;
      auto& job = jobs[i];
      try {
        if (header.contains("error"))
          throw Error("MpiExecutor: job " + std::to_string(i) + " failed on rank " + std::to_string(worker) + ": " +
                      header.at("error").get<std::string>());
        results[i].score = mpi_detail::from_bits(header.at("score").get<std::uint64_t>());
        if (job.training_steps > 0) {
          if (payload.empty()) throw Error(where + ": training job " + std::to_string(i) + " returned no agent");
          if (job.trained_in_place != nullptr) {
            io::TensorFile file = io::parse_safetensors(payload, where);
            job.trained_in_place->load(file, "agent");
            // The worker keeps this state under its digest; mirror that.
            auto& cache = caches_[static_cast<std::size_t>(worker)];
            const auto evicted = cache.insert(mpi_detail::digest(payload), payload.size(), config_.worker_cache_bytes);
            auto& evict = pending_evictions_[static_cast<std::size_t>(worker)];
            evict.insert(evict.end(), evicted.begin(), evicted.end());
          } else {
            results[i].trained.emplace(mpi_detail::deserialize_agent(*job.agent, payload, where));
          }
        }
      } catch (const Error&) {
        errors[i] = std::current_exception();
      }
      dispatch(worker);
    }
  }

  /// Throws when a worker has held its job longer than job_timeout_seconds (see the config).
  template <class Job>
  void check_hung_workers(const std::vector<std::size_t>& running,
                          const std::vector<std::chrono::steady_clock::time_point>& started, std::size_t n,
                          const std::vector<Job>& jobs) {
    const auto now = std::chrono::steady_clock::now();
    for (int w = 1; w < ranks_; ++w) {
      const std::size_t i = running[static_cast<std::size_t>(w)];
      if (i == n) continue;
      const double held = std::chrono::duration<double>(now - started[static_cast<std::size_t>(w)]).count();
      if (held <= config_.job_timeout_seconds) continue;
      // The hung rank cannot be finalized with: abort the MPI job at exit instead.
      mpi_detail::communication_failed() = true;
      const auto& job = jobs[i];
      char limit[32];
      std::snprintf(limit, sizeof limit, "%g", config_.job_timeout_seconds);
      throw Error(
          "MpiExecutor: rank " + std::to_string(w) + " has not returned job " + std::to_string(i) + " (" +
          (job.training_steps > 0 ? std::to_string(job.training_steps) + " training steps" : std::string("a score")) +
          ") after " + std::to_string(static_cast<long long>(held)) + " s, more than job_timeout_seconds = " + limit +
          " s: taken as hung. The run directory's latest checkpoint "
          "is complete; resume from it, on any number of ranks (the MPI job is aborted)");
    }
  }

  void receive(const MPI_Status& probed, std::string& buffer) {
    int count = 0;
    check(MPI_Get_count(&probed, MPI_BYTE, &count), "MPI_Get_count");
    buffer.resize(static_cast<std::size_t>(count));
    MPI_Status status;
    check(MPI_Recv(buffer.data(), count, MPI_BYTE, probed.MPI_SOURCE, probed.MPI_TAG, MPI_COMM_WORLD, &status),
          "MPI_Recv from rank " + std::to_string(probed.MPI_SOURCE));
  }

  void send(const std::string& message, int to, int tag, const std::string& what) {
    if (message.size() > static_cast<std::size_t>(INT_MAX))
      throw Error("MpiExecutor: " + what + " is " + std::to_string(message.size()) +
                  " bytes, more than one MPI message holds (2 GiB); reduce the replay capacity");
    check(MPI_Send(message.data(), static_cast<int>(message.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD),
          "MPI_Send of " + what + " to rank " + std::to_string(to));
  }

  void check(int code, const std::string& what) {
    if (code == MPI_SUCCESS) return;
    mpi_detail::communication_failed() = true;
    throw Error("MpiExecutor rank " + std::to_string(rank_) + ": " + what + " failed: " + mpi_detail::error_text(code) +
                " (a rank died?). The run directory's latest checkpoint is complete; "
                "resume from it on any number of ranks");
  }

  /// mpirun binds each rank to one core by default (OpenMPI, ≤ 2 ranks): lanes beyond the cores
  /// a rank may run on only take turns. Say so once, with the launch option that fixes it.
  void warn_if_lanes_exceed_binding() const {
    cpu_set_t cpus;
    CPU_ZERO(&cpus);
    if (sched_getaffinity(0, sizeof cpus, &cpus) != 0) return;
    const int usable = CPU_COUNT(&cpus);
    if (config_.lanes_per_rank <= static_cast<std::size_t>(usable)) return;
    std::fprintf(stderr,
                 "roel MpiExecutor: %zu lanes per rank, but rank 0 may run on %d core(s) only: launch with "
                 "`mpirun --map-by slot:PE=%zu` (or --bind-to none; Slurm: --cpus-per-task=%zu)\n",
                 config_.lanes_per_rank, usable, config_.lanes_per_rank, config_.lanes_per_rank);
  }

  /// When a rank dies, OpenMPI's launcher ends the others with SIGTERM: say what happened and
  /// what is safe, instead of vanishing. Checkpoints are written atomically, so whatever the
  /// main thread was doing leaves the previous one intact.
  static void install_termination_message() {
    struct sigaction action {};
    action.sa_handler = [](int) {
      static const char text[] =
          "\nroel MpiExecutor (rank 0): terminated by the MPI runtime: a rank died or the job was cancelled. "
          "The run directory's latest checkpoint is complete; resume from it, on any number of ranks.\n";
      [[maybe_unused]] const auto written = ::write(STDERR_FILENO, text, sizeof text - 1);
      ::_exit(143);
    };
    sigemptyset(&action.sa_mask);
    sigaction(SIGTERM, &action, nullptr);
  }

  MpiExecutorConfig config_;
  int rank_ = 0, ranks_ = 1;
  bool stopped_ = false;
  std::vector<mpi_detail::CacheMirror> caches_;
  std::vector<std::vector<std::uint64_t>> pending_evictions_;
  Statistics statistics_;
};

}  // namespace roel::exec
