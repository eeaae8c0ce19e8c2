// roel_example_train_mpi — ROEL (POET + DADS) on BipedalWalker across MPI ranks.
//
//   mpiexec -n R roel_example_train_mpi [--iterations N] [--steps N] [--run-dir DIR] [--resume]
//                                       [--seed N] [--reproduce-every M] [--capacity N] [--open-mc]
//                                       [--coordinator-only] [--job-costs] [--environment-copies K]
//
// Rank 0 runs the POET loop and writes the run directory; every other rank serves jobs. The
// run is the same, bit for bit, as roel_example_train's with the same settings, on any number of
// ranks, and --resume continues it on any number of ranks. Defaults are the paper's (A.2).
//   --open-mc           every child passes the minimal criterion and every pair may reproduce
//                       (a scaling probe: reproduction, PATA-EC and transfers all run early)
//   --job-costs         first times one DADS training step, one evaluation cell and one agent
//                       state's serialization on rank 0, alone (the inputs of the scaling model)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include <roel/exec/mpi.hpp>
#include <roel/poet.hpp>

namespace {

using Learner = roel::dads::DadsLearner<roel::BipedalWalker>;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Times the jobs the scaling model is built from, on this rank alone.
void print_job_costs(const Learner& initial, std::uint64_t seed) {
  roel::BipedalWalker env(roel::TerrainEncoding::flat(), 1);
  Learner agent = initial;
  roel::Rng rng = roel::Rng::stream(seed, {1}, roel::Purpose::training);
  // The first step fills an empty replay buffer: time later ones too, and split one into its
  // collection (what vectorized environment copies could shorten) and its updates.
  for (int s = 0; s < 3; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    agent.train(env, 1, rng);
    std::printf("job cost: DADS training step %d: %.3f s\n", s + 1, seconds_since(t0));
  }
  for (const int copies : {1, 4, 16}) {
    roel::dads::DadsLearnerConfig c = agent.config();
    c.agent.environment_copies = copies;
    Learner collector(c, agent.prior(), rng);
    const auto t0 = std::chrono::steady_clock::now();
    collector.agent().collect(env, c.agent.collect_steps, rng);
    std::printf("job cost: of which collection (%d environment steps, %d environment copies): %.3f s\n",
                c.agent.collect_steps, copies, seconds_since(t0));
  }
  for (int e = 0; e < 2; ++e) {
    const auto t0 = std::chrono::steady_clock::now();
    roel::Rng eval = roel::Rng::stream(seed, {2, std::uint64_t(e)}, roel::Purpose::evaluation);
    const double score = agent.score(env, eval);
    std::printf("job cost: evaluation cell (score, %d episodes): %.3f s (score %.4f)\n",
                agent.config().agent.evaluation_episodes, seconds_since(t0), score);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::string bytes = roel::mpi_detail::serialize_agent(agent);
  const double save = seconds_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  const Learner back = roel::mpi_detail::deserialize_agent(initial, bytes, "job costs");
  std::printf("job cost: agent state %.1f MB, serialize %.3f s, deserialize %.3f s\n", bytes.size() / 1e6, save,
              seconds_since(t1));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ROEL (POET + DADS) on BipedalWalker across MPI ranks"};
  roel::PoetConfig config;
  std::string run_dir = "runs/roel_mpi";
  bool resume = false, open_mc = false, coordinator_only = false, job_costs = false;
  app.add_option("--iterations", config.iterations, "POET iterations (paper: 24)");
  app.add_option("--steps", config.training_steps_per_iteration, "training steps per pair per iteration (paper: 40)");
  app.add_option("--seed", config.seed, "master seed");
  app.add_option("--reproduce-every", config.reproduce_every, "reproduction every M iterations (paper: 3)");
  app.add_option("--capacity", config.capacity, "active ea-pairs at most (paper: 6)");
  app.add_option("--run-dir", run_dir, "run directory (config, metrics.jsonl, checkpoints)");
  app.add_flag("--resume", resume, "continue the run in --run-dir from its latest checkpoint");
  app.add_flag("--open-mc", open_mc, "every child passes the minimal criterion (scaling probe)");
  app.add_flag("--coordinator-only", coordinator_only, "rank 0 only coordinates, runs no jobs");
  app.add_flag("--job-costs", job_costs, "time one training step, one evaluation cell, one agent state first");
  int environment_copies = 1;
  app.add_option("--environment-copies", environment_copies,
                 "environments each pair collects from in lockstep (1: the paper's single environment)");
  // Parse on every rank: all ranks must build the same template agent.
  CLI11_PARSE(app, argc, argv);
  if (open_mc) {
    config.reproduction_threshold = -1e9;
    config.mc_lower = -1e9;
    config.mc_upper = 1e9;
  }

  try {
    roel::MpiExecutorConfig options;
    options.coordinator_runs_jobs = !coordinator_only;
    roel::MpiExecutor executor(options);
    roel::Rng init = roel::Rng::stream(config.seed, {0}, roel::Purpose::initialization);
    roel::dads::DadsLearnerConfig learner_config;
    learner_config.agent.environment_copies = environment_copies;
    Learner agent(learner_config, roel::dads::DiscreteUniformPrior(20), init);
    if (!executor.is_coordinator()) {
      executor.serve<roel::BipedalWalker>(agent);
      return 0;
    }
    if (job_costs) print_job_costs(agent, config.seed);
    auto poet = resume ? roel::ROEL<roel::MpiExecutor>::resume(run_dir, agent, executor, config.iterations)
                       : roel::ROEL<roel::MpiExecutor>(config, roel::TerrainEncoding::flat(), agent, executor);
    std::printf("ROEL on BipedalWalker: %d iterations, %d training steps per pair, %d ranks (%zu running jobs)\n",
                poet.config().iterations, poet.config().training_steps_per_iteration, executor.ranks(),
                executor.workers());
    std::fflush(stdout);
    const int first = poet.iteration();
    poet.run(run_dir);
    std::printf("\niteration  pairs  jobs-seconds: reproduce  optimize  transfer  total\n");
    for (const auto& line : roel::RunDirectory(run_dir).read_metrics()) {
      if (line.at("iteration").get<int>() < first) continue;
      const auto& t = line.at("timings_seconds");
      const double r = t.at("reproduce"), o = t.at("optimize"), x = t.at("transfer");
      std::printf("%9d  %5zu  %22.2f  %8.2f  %8.2f  %5.2f\n", line.at("iteration").get<int>(), line.at("pairs").size(), r,
                  o, x, r + o + x);
    }
    const auto& s = executor.statistics();
    std::printf("jobs: %zu on workers, %zu on rank 0; agent states sent %zu, reused from worker caches %zu; %.1f MB sent\n",
                s.jobs_on_workers, s.jobs_on_coordinator, s.agent_states_sent, s.agent_states_reused, s.bytes_sent / 1e6);
  } catch (const roel::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
