#pragma once
/// POET's parallel work as data: each job is one agent in one environment — a pair's training
/// steps, or an evaluation cell (agent × environment) of the minimal criterion, PATA-EC, a
/// child's initial agent or a transfer. Jobs hold everything they depend on (the agent, the
/// encoding and terrain seed, the rng streams), not closures, so an executor may run them in
/// another process (MpiExecutor serializes them) as well as on this thread or a pool. They live
/// in exec/ because they are the executors' protocol: poet/ uses exec/, never the other way.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "roel/concepts.hpp"
#include "roel/core/rng.hpp"

namespace roel::exec {

/// One job of the POET loop.
///
/// Semantics (the same wherever it runs): build `Env(encoding, terrain_seed)`; if
/// `training_steps` > 0, train the agent (in place for `trained_in_place`, else a copy) for that
/// many steps drawing from `training`; then score it on the same environment drawing from
/// `evaluation`.
template <class Env, class Agent>
struct PoetJob {
  using Encoding = typename Env::Encoding;
  /// The agent as it is; read only, shared by many jobs of a batch.
  const Agent* agent = nullptr;
  /// A pair's own optimization step: the agent (== `agent`) to train in place. An agent trained
  /// in place appears in no other job of the same batch, so jobs never race on it.
  Agent* trained_in_place = nullptr;
  Encoding encoding{};
  std::uint64_t terrain_seed = 0;
  int training_steps = 0;  ///< 0: an evaluation cell (score only)
  Rng training{};
  Rng evaluation{};

  /// Relative cost, for schedulers that start the largest jobs first: a training step (a DADS
  /// step is 500 environment steps plus 64 SAC updates) outweighs a score by far.
  std::int64_t cost() const noexcept { return 1 + 1000 * static_cast<std::int64_t>(training_steps); }
};

/// What a job returns: its score, and the trained copy for training jobs not in place.
template <class Agent>
struct PoetJobResult {
  double score = 0.0;
  std::optional<Agent> trained;
};

/// Runs `job` on the calling thread (the reference semantics every executor reproduces).
template <class Env, class Agent>
PoetJobResult<Agent> run_poet_job(const PoetJob<Env, Agent>& job) {
  Env env(job.encoding, job.terrain_seed);
  PoetJobResult<Agent> result;
  Rng training = job.training, evaluation = job.evaluation;
  if (job.trained_in_place != nullptr) {
    if (job.training_steps > 0) job.trained_in_place->train(env, job.training_steps, training);
    result.score = static_cast<double>(job.trained_in_place->score(env, evaluation));
  } else if (job.training_steps > 0) {
    result.trained.emplace(*job.agent);
    result.trained->train(env, job.training_steps, training);
    result.score = static_cast<double>(result.trained->score(env, evaluation));
  } else {
    result.score = static_cast<double>(job.agent->score(env, evaluation));
  }
  return result;
}

/// Runs a batch of jobs on `executor`, results in job order: through `run_jobs` when it has it
/// (RunsPoetJobs, concepts.hpp), else one closure per job through `map`.
template <class Env, class Agent, class Exec>
std::vector<PoetJobResult<Agent>> run_poet_jobs(Exec& executor, std::vector<PoetJob<Env, Agent>>& jobs) {
  if constexpr (RunsPoetJobs<Exec, Env, Agent>) {
    return executor.run_jobs(jobs);
  } else {
    return executor.map(jobs.size(), [&](std::size_t i) { return run_poet_job(jobs[i]); });
  }
}

}  // namespace roel::exec
