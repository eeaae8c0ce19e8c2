// POET across MPI ranks: the same seed gives the same run as the serial (and thread) executor,
// bit for bit: metrics lines and checkpoint files. Runs under mpiexec; rank 0 checks, the other
// ranks serve jobs. Modes:
//   --mode compare                 the MPI run (rank 0 running jobs too, or only coordinating
//   [--coordinator-only]           with --coordinator-only) equals the serial and 2-thread runs
//   --mode die --run-dir D         the worker kills itself (SIGKILL) after some jobs; the launcher
//                                  must then end the run (checked by worker_death.sh)
//   --mode resume --run-dir D      resumes D on however many ranks it is given and checks that
//                                  the finished run equals the straight serial run
//   --mode hang --run-dir D        the worker stops answering (blocks forever) after some jobs;
//                                  rank 0's job timeout must end the run (worker_death.sh)
// Compare runs give every rank 2 lanes (exec/lanes.hpp), so lanes are checked across processes.
// The learner is the real DADS learner (networks, Adam moments, replay, reward rng all travel),
// made tiny on PointMass so the test takes seconds.
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <roel/envs/point_mass.hpp>
#include <roel/exec/mpi.hpp>
#include <roel/roel.hpp>

#include "support/fixtures.hpp"

namespace fs = std::filesystem;

namespace {

using Base = roel::dads::DadsLearner<roel::envs::PointMass>;

/// Jobs (scores) this process runs before it kills itself (or hangs); 0: never.
int scores_until_death = 0;
bool hang_instead = false;

/// The DADS learner, able to die mid-job like a crashed or killed node, or to hang like a
/// deadlocked one (alive, never answering).
struct Learner : Base {
  using Base::Base;
  double score(roel::envs::PointMass& env, roel::Rng& rng) const {
    if (scores_until_death > 0 && --scores_until_death == 0) {
      if (!hang_instead) ::raise(SIGKILL);
      for (;;) ::pause();
    }
    return Base::score(env, rng);
  }
};

Learner tiny_agent(std::uint64_t seed) {
  roel::Rng init = roel::Rng::stream(seed, {0}, roel::Purpose::initialization);
  return Learner(roel::testing::tiny_dads_config(), roel::dads::DiscreteUniformPrior(4), init);
}

roel::poet::PoetConfig tiny_config() {
  return roel::testing::tiny_poet_config(
      {.seed = 11, .iterations = 7, .training_steps_per_iteration = 2, .children_per_parent = 2, .max_admitted = 2});
}

template <class Exec>
using Poet = roel::poet::POET<roel::envs::PointMass, Learner, roel::poet::PataEc, Exec>;

fs::path fresh_dir(const std::string& name) { return roel::testing::scratch_dir("test_mpi", name); }

/// What a run leaves: metrics (without wall-clock timings) and the latest checkpoint's files.
struct RunRecord {
  std::vector<nlohmann::json> metrics;
  std::string latest, state, agents;
  bool operator==(const RunRecord&) const = default;
};

RunRecord record(const fs::path& dir) {
  RunRecord r;
  r.metrics = roel::testing::metrics_without_timings(dir);
  r.latest = roel::io::read_file(dir / "checkpoints" / "latest");
  while (!r.latest.empty() && r.latest.back() == '\n') r.latest.pop_back();
  r.state = roel::io::read_file(dir / "checkpoints" / r.latest / "state.json");
  r.agents = roel::io::read_file(dir / "checkpoints" / r.latest / "agents.safetensors");
  return r;
}

RunRecord serial_run(const std::string& name) {
  roel::exec::SerialExecutor serial;
  const fs::path dir = fresh_dir(name);
  Poet<roel::exec::SerialExecutor>(tiny_config(), roel::envs::PointMassEncoding{}, tiny_agent(1), serial).run(dir);
  RunRecord r = record(dir);
  fs::remove_all(dir);
  return r;
}

int failures = 0;
void expect(bool condition, const std::string& what) {
  std::printf("%s: %s\n", condition ? "ok" : "FAILED", what.c_str());
  if (!condition) ++failures;
}

std::string describe(const RunRecord& r) {
  return std::to_string(r.metrics.size()) + " iterations, checkpoint " + r.latest + ", " +
         std::to_string(r.agents.size()) + " agent bytes";
}

void compare(roel::exec::MpiExecutor& executor, const RunRecord& reference, const std::string& label) {
  const fs::path dir = fresh_dir("mpi_" + label);
  Poet<roel::exec::MpiExecutor> poet(tiny_config(), roel::envs::PointMassEncoding{}, tiny_agent(1), executor);
  poet.run(dir);
  const RunRecord r = record(dir);
  fs::remove_all(dir);
  expect(r.metrics == reference.metrics, label + ": metrics lines equal the serial run's");
  expect(r.latest == reference.latest && r.state == reference.state,
         label + ": checkpoint state equals the serial run's");
  expect(r.agents == reference.agents, label + ": checkpoint agent tensors equal the serial run's, byte for byte");
}

/// A job that throws on a worker comes back as a roel::Error naming the job, its rank and the
/// cause; the executor stays usable.
void failing_job_is_reported(roel::exec::MpiExecutor& executor, bool coordinator_runs_jobs) {
  const Learner agent = tiny_agent(1);
  std::vector<roel::exec::PoetJob<roel::envs::PointMass, Learner>> jobs(
      4, {&agent, nullptr, roel::envs::PointMassEncoding{}, 0, 0, roel::Rng(1), roel::Rng(2)});
  jobs[2].encoding.box_size = -1.0;  // PointMass refuses it when the job builds its environment
  std::string message;
  try {
    executor.run_jobs(jobs);
  } catch (const roel::Error& e) {
    message = e.what();
  }
  expect(message.find("box_size") != std::string::npos, "a failing job is rethrown on rank 0: " + message);
  if (!coordinator_runs_jobs)
    expect(message.find("job 2 failed on rank 1") != std::string::npos, "the error names the job and the rank");
  jobs[2].encoding.box_size = 2.0;
  const auto results = executor.run_jobs(jobs);
  roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
  roel::Rng rng(2);
  expect(results.size() == 4 && results[3].score == agent.score(env, rng),
         "after a failed batch the executor runs the next one, equal to a local score");
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode = "compare", run_dir;
  bool coordinator_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    if (key == "--coordinator-only")
      coordinator_only = true;
    else if (key == "--mode" && i + 1 < argc)
      mode = argv[++i];
    else if (key == "--run-dir" && i + 1 < argc)
      run_dir = argv[++i];
  }
  try {
    if (mode == "compare") {
      const RunRecord reference = serial_run("serial");
      {
        roel::exec::MpiExecutorConfig config;
        config.coordinator_runs_jobs = !coordinator_only;
        // A budget of a few agents per worker: evictions happen and must stay in step.
        config.worker_cache_bytes = reference.agents.size() / 2;
        config.lanes_per_rank = 2;
        roel::exec::MpiExecutor executor(config);
        if (!executor.is_coordinator()) {
          executor.serve<roel::envs::PointMass>(tiny_agent(1));
          return 0;
        }
        const bool coordinator_runs_jobs = config.coordinator_runs_jobs;
        const std::string label = coordinator_runs_jobs ? "rank 0 runs jobs too" : "rank 0 coordinates only";
        if (coordinator_runs_jobs) {
          std::printf("serial run: %s\n", describe(reference).c_str());
          roel::exec::ThreadExecutor threads(2);
          const fs::path dir = fresh_dir("threads");
          Poet<roel::exec::ThreadExecutor>(tiny_config(), roel::envs::PointMassEncoding{}, tiny_agent(1), threads)
              .run(dir);
          expect(record(dir) == reference, "2 threads: the run equals the serial run");
          fs::remove_all(dir);
          // 5 workers: batches of 1 or 2 jobs get 5 or 2 lanes each (exec/lanes.hpp).
          roel::exec::ThreadExecutor wide(5);
          Poet<roel::exec::ThreadExecutor>(tiny_config(), roel::envs::PointMassEncoding{}, tiny_agent(1), wide)
              .run(dir);
          expect(record(dir) == reference,
                 "5 threads, spare ones lent to jobs as lanes: the run equals the serial run");
          fs::remove_all(dir);
        }
        compare(executor, reference, label);
        const auto& s = executor.statistics();
        std::printf("%s: %zu jobs on workers, %zu on rank 0; agent states sent %zu, reused from worker caches %zu\n",
                    label.c_str(), s.jobs_on_workers, s.jobs_on_coordinator, s.agent_states_sent,
                    s.agent_states_reused);
        expect(executor.ranks() < 2 || s.jobs_on_workers > 0, label + ": worker ranks ran jobs");
        expect(executor.ranks() < 2 || s.agent_states_reused > 0, label + ": workers reused cached agent states");
        if (!coordinator_runs_jobs) expect(s.jobs_on_coordinator == 0, label + ": rank 0 ran no job");
        failing_job_is_reported(executor, coordinator_runs_jobs);
      }
    } else if (mode == "die" || mode == "hang" || mode == "resume") {
      if (run_dir.empty()) throw roel::Error("test_mpi: --mode " + mode + " needs --run-dir");
      roel::exec::MpiExecutorConfig config;
      config.coordinator_runs_jobs = mode == "resume";
      if (mode == "hang") config.job_timeout_seconds = 5;  // jobs here take milliseconds
      roel::exec::MpiExecutor executor(config);
      if (!executor.is_coordinator()) {
        if (mode != "resume") scores_until_death = 40;
        hang_instead = mode == "hang";
        executor.serve<roel::envs::PointMass>(tiny_agent(1));
        return 0;
      }
      if (mode != "resume") {
        Poet<roel::exec::MpiExecutor>(tiny_config(), roel::envs::PointMassEncoding{}, tiny_agent(1), executor)
            .run(run_dir);
        std::printf("the run finished: its worker never died\n");
        return 0;
      }
      const RunRecord reference = serial_run("straight");
      auto poet = Poet<roel::exec::MpiExecutor>::resume(run_dir, tiny_agent(1), executor);
      std::printf("resuming at iteration %d on %d ranks\n", poet.iteration(), executor.ranks());
      expect(poet.iteration() > 0 && poet.iteration() < tiny_config().iterations,
             "the dead run stopped mid-way with a checkpoint");
      poet.run(run_dir);
      expect(record(run_dir) == reference,
             "resumed on " + std::to_string(executor.ranks()) + " ranks, the run equals the straight serial run");
    } else {
      throw roel::Error("test_mpi: key '--mode' = " + mode + ": expected compare, die, hang or resume");
    }
  } catch (const roel::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return failures == 0 ? 0 : 1;
}
