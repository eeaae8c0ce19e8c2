#pragma once
// `roel train` — ROEL (POET + DADS) on BipedalWalker, or original POET (ES) with --learner es.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

#include <roel/roel.hpp>
#ifdef ROEL_HAVE_MPI
#include <roel/exec/mpi.hpp>
#endif

#include "settings.hpp"
#include "subcommand.hpp"
#include "toml_config.hpp"

namespace roel::cli {

class TrainCommand {
 public:
  void add(CLI::App& root) {
    app_ = root.add_subcommand("train", "ROEL (POET + DADS) on BipedalWalker; --learner es for original POET");
    app_->footer(
        "Defaults are the paper's (appendix A.1, A.2); configs/paper.toml spells them out. With --resume,\n"
        "the run's own settings are used; only --poet.iterations (to extend) and the executor options apply.\n"
        "Across processes and nodes: mpiexec -n R roel train --executor mpi [--lanes-per-rank K] (docs/cluster.md).");
    add_toml_config(*app_);
    app_->add_option("--run-dir", run_dir_, "run directory: config.json, metrics.jsonl, checkpoints/")
        ->capture_default_str();
    app_->add_flag("--resume", resume_, "continue the run in --run-dir from its latest checkpoint");
    app_->add_option("--threads", threads_, "worker threads (0: all cores) of --executor threads")
        ->capture_default_str();
    app_->add_option("--executor", executor_,
                     "threads (this machine) or mpi (run under mpiexec/srun: rank 0 runs the loop, the others jobs)")
        ->capture_default_str();
    app_->add_option("--lanes-per-rank", lanes_per_rank_, "mpi: threads each rank gives its job (cores per rank)")
        ->capture_default_str();
    app_->add_option("--job-timeout", job_timeout_,
                     "mpi: seconds a worker may hold one job before it is taken as hung and the run stops (0: none)")
        ->capture_default_str();
    app_->add_flag("--coordinator-only", coordinator_only_, "mpi: rank 0 only coordinates and runs no jobs");
    app_->add_option("--learner", learner_, "dads (ROEL) or es (original POET, extrinsic return)")
        ->capture_default_str();
    app_->add_option("--seed", poet_.seed, "master seed")->capture_default_str();
    add_poet_options(*app_, poet_);
    add_terrain_options(*app_, terrain_);
    add_dads_options(*app_, dads_);
  }
  CLI::App* app() const noexcept { return app_; }

  /// Throws roel::Error naming the first setting out of range (for a new run).
  void settings_check() const {
    if (learner_ != "dads" && learner_ != "es")
      throw Error::invalid("roel train", "learner", learner_, "'dads' or 'es'");
    poet_.validate("roel train settings");
    terrain_.validate("roel train settings");
    dads_.learner_config("roel train settings");
  }

  /// `on_iteration` sees each iteration's metrics line (the progress line is printed without it).
  int run(const ProgressCallback& on_iteration = {}) {
    apply_toml_config(*app_);
    if (executor_ == "mpi") return run_mpi();
    if (executor_ != "threads")
      throw Error::invalid("roel train", "executor", executor_, "'threads' (this machine) or 'mpi' (under mpiexec)");
    exec::ThreadExecutor executor(threads_);
    return train(executor, resolve(), on_iteration);
  }

 private:
  /// What a run trains, from the flags (a new run) or the run's config.json (--resume).
  /// The seed too: the initial agent is built from it, and a run stopped before its first
  /// checkpoint resumes from that agent, so --resume must take the run's seed, not the flag's.
  struct Resolved {
    std::string learner = "dads";
    DadsSettings dads;
    envs::TerrainMutation terrain;
    std::uint64_t seed = 0;
    nlohmann::json to_json() const {
      return {{"learner", learner}, {"dads", dads.to_json()}, {"terrain", terrain.to_json()}, {"seed", seed}};
    }
    static Resolved from_json(const nlohmann::json& j) {
      return {j.at("learner").get<std::string>(), DadsSettings::from_json(j.at("dads"), "settings from rank 0"),
              envs::TerrainMutation::from_json(j.at("terrain"), "settings from rank 0"),
              j.at("seed").get<std::uint64_t>()};
    }
  };

  Resolved resolve() const {
    if (!resume_) {
      settings_check();
      return {learner_, dads_, terrain_, poet_.seed};
    }
    const std::filesystem::path dir(run_dir_);
    const auto config = io::RunDirectory(dir).read_config();
    const std::string where = (dir / "config.json").string();
    Resolved r;
    const auto learner = config.find("learner");  // runs made before --learner have none: ROEL's
    r.learner = learner == config.end() ? "dads" : learner->is_string() ? learner->get<std::string>() : learner->dump();
    if (r.learner != "dads" && r.learner != "es") throw Error::invalid(where, "learner", r.learner, "'dads' or 'es'");
    if (r.learner == "dads") r.dads = DadsSettings::from_json(config.at("dads"), where);
    if (config.contains("terrain")) r.terrain = envs::TerrainMutation::from_json(config.at("terrain"), where);
    r.seed = config.at("poet").value("seed", std::uint64_t{0});
    return r;
  }

  template <class Executor>
  int train(Executor& executor, const Resolved& settings, const ProgressCallback& on_iteration = {}) {
    const auto start = std::chrono::steady_clock::now();
    const std::filesystem::path dir(run_dir_);
    if (settings.learner == "dads") {
      auto agent = settings.dads.make_learner<envs::BipedalWalker>(settings.seed);
      auto poet = resume_ ? ROEL<Executor>::resume(dir, agent, executor, extend_iterations())
                          : ROEL<Executor>(checked(poet_), envs::TerrainEncoding::flat(), agent, executor);
      const envs::TerrainMutation terrain = settings.terrain;
      poet.set_mutation([terrain](const envs::TerrainEncoding& e, Rng& rng) { return e.mutate(rng, terrain); });
      announce("ROEL (POET + DADS)", poet.config(), poet.iteration(), executor);
      poet.run(dir,
               {{"command", "train"},
                {"learner", "dads"},
                {"dads", settings.dads.to_json()},
                {"terrain", terrain.to_json()}},
               iteration_callback(poet, on_iteration));
      summary(poet, dir, start);
    } else {
      poet::PoetConfig c = resume_ ? poet_ : original_poet_with_overrides();
      auto agent = es_learner(settings.seed);
      auto poet = resume_ ? OriginalPOET<Executor>::resume(dir, agent, executor, extend_iterations())
                          : OriginalPOET<Executor>(checked(c), envs::TerrainEncoding::flat(), agent, executor);
      announce("original POET (ES)", poet.config(), poet.iteration(), executor);
      poet.run(dir, {{"command", "train"}, {"learner", "es"}}, iteration_callback(poet, on_iteration));
      summary(poet, dir, start);
    }
    return 0;
  }

  /// POET's per-iteration hook from a ProgressCallback (none: POET prints its progress line).
  template <class Poet>
  static std::function<void(const nlohmann::json&)> iteration_callback(const Poet& poet,
                                                                       const ProgressCallback& callback) {
    if (!callback) return {};
    return
        [&poet, callback](const nlohmann::json& line) { callback(line, poet.iteration(), poet.config().iterations); };
  }

  static rl::EsLearner<envs::BipedalWalker> es_learner(std::uint64_t seed) {
    Rng init = Rng::stream(seed, {0}, Purpose::initialization);
    return rl::EsLearner<envs::BipedalWalker>(rl::EsConfig{}, init);
  }

  /// Under mpiexec: rank 0 resolves the settings and sends them to every rank (so all build the
  /// same template agent, also on --resume, where only rank 0 need see the run directory), then
  /// runs the loop; the other ranks serve jobs.
  int run_mpi() {
#ifdef ROEL_HAVE_MPI
    exec::MpiExecutorConfig options;
    options.coordinator_runs_jobs = !coordinator_only_;
    options.lanes_per_rank = lanes_per_rank_;
    options.job_timeout_seconds = job_timeout_;
    if (lanes_per_rank_ == 0) throw Error::invalid("roel train", "lanes-per-rank", 0, "at least 1");
    if (!(job_timeout_ >= 0)) throw Error::invalid("roel train", "job-timeout", job_timeout_, "seconds ≥ 0 (0: none)");
    exec::MpiExecutor executor(options);
    std::string shared;
    if (executor.is_coordinator()) {
      try {
        shared = resolve().to_json().dump();
      } catch (const Error& e) {
        executor.broadcast(nlohmann::json{{"error", e.what()}}.dump());  // workers must not wait forever
        throw;
      }
    }
    const auto message = nlohmann::json::parse(executor.broadcast(shared));
    if (message.contains("error")) return 2;  // rank 0 reports it
    const Resolved settings = Resolved::from_json(message);
    if (!executor.is_coordinator()) {
      if (settings.learner == "dads")
        executor.serve<envs::BipedalWalker>(settings.dads.make_learner<envs::BipedalWalker>(settings.seed));
      else
        executor.serve<envs::BipedalWalker>(es_learner(settings.seed));
      return 0;
    }
    train(executor, settings);
    const auto& st = executor.statistics();
    std::printf(
        "MPI: %d ranks; jobs %zu on workers, %zu on rank 0; agent states sent %zu, reused from worker caches %zu; "
        "%.1f MB sent, %.1f MB received\n",
        executor.ranks(), st.jobs_on_workers, st.jobs_on_coordinator, st.agent_states_sent, st.agent_states_reused,
        st.bytes_sent / 1e6, st.bytes_received / 1e6);
    return 0;
#else
    throw Error::invalid(
        "roel train", "executor", executor_,
        "'threads': this roel was built without MPI (Debian: libopenmpi-dev openmpi-bin, then rebuild)");
#endif
  }

  /// --poet.iterations on --resume: how far to run the run (0: its own length).
  int extend_iterations() const {
    if (app_->count("--poet.iterations") == 0) return 0;
    if (poet_.iterations <= 0)
      throw Error::invalid("roel train", "poet.iterations", poet_.iterations, "a positive number of iterations");
    return poet_.iterations;
  }

  static poet::PoetConfig checked(const poet::PoetConfig& c) {
    c.validate("roel train settings");
    return c;
  }

  // Original POET's thresholds are on extrinsic return (poet.md); options given explicitly
  // (flag or config file) still override them.
  poet::PoetConfig original_poet_with_overrides() const {
    poet::PoetConfig c = poet::PoetConfig::original_poet();
    c.seed = poet_.seed;
    poet::PoetConfig::for_each_setting([&](const char* key, auto member, const char*) {
      if (std::string_view(key) == "seed") return;  // --seed, taken above
      if (app_->count(std::string("--poet.") + key) > 0) c.*member = poet_.*member;
    });
    return c;
  }

  template <class Executor>
  void announce(const char* what, const poet::PoetConfig& c, int iteration, const Executor& executor) const {
    std::printf("%s on BipedalWalker: %s iteration %d of %d, %d training steps per pair, %s\n", what,
                resume_ ? "resuming at" : "starting at", iteration, c.iterations, c.training_steps_per_iteration,
                where_jobs_run(executor).c_str());
    std::fflush(stdout);
  }
  static std::string where_jobs_run(const exec::ThreadExecutor& e) {
    return std::to_string(e.workers()) + " threads (a batch of fewer jobs shares them as lanes)";
  }
#ifdef ROEL_HAVE_MPI
  std::string where_jobs_run(const exec::MpiExecutor& e) const {
    return std::to_string(e.ranks()) + " MPI ranks (" + std::to_string(e.workers()) + " running jobs, " +
           std::to_string(lanes_per_rank_) + " lanes each)";
  }
#endif

  template <class Poet>
  static void summary(const Poet& poet, const std::filesystem::path& dir, std::chrono::steady_clock::time_point start) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("\n%d iterations done (%.1f s this session); %zu active pairs, %zu archived, ANNECS %d\n",
                poet.iteration(), seconds, poet.active().size(), poet.archive().size(), poet.annecs());
    for (const auto& p : poet.active())
      std::printf("  pair %llu  %-44s score %.4f\n", static_cast<unsigned long long>(p.id), p.encoding.name().c_str(),
                  p.score());
    std::printf("outputs: %s/config.json, %s/metrics.jsonl, %s/checkpoints/\n", dir.c_str(), dir.c_str(), dir.c_str());
    std::printf("next: roel eval --run-dir %s   |   roel render --run-dir %s\n", dir.c_str(), dir.c_str());
  }

  CLI::App* app_ = nullptr;
  poet::PoetConfig poet_;
  DadsSettings dads_;
  envs::TerrainMutation terrain_;
  std::string run_dir_ = "runs/roel";
  std::string learner_ = "dads";
  bool resume_ = false;
  std::size_t threads_ = 0;
  std::string executor_ = "threads";
  std::size_t lanes_per_rank_ = 1;
  double job_timeout_ = 3600;
  bool coordinator_only_ = false;
};

}  // namespace roel::cli
