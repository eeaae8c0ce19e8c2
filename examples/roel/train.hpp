#pragma once
// `roel train` — ROEL (POET + DADS) on BipedalWalker, or original POET (ES) with --learner es.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include <roel/io/toml_config.hpp>
#include <roel/poet.hpp>

#include "settings.hpp"

namespace roel::cli {

class TrainCommand {
 public:
  void add(CLI::App& root) {
    app_ = root.add_subcommand("train", "ROEL (POET + DADS) on BipedalWalker; --learner es for original POET");
    app_->footer(
        "Defaults are the paper's (appendix A.1, A.2); configs/paper.toml spells them out. With --resume,\n"
        "the run's own settings are used; only --poet.iterations (to extend) and --threads apply.");
    io::add_toml_config(*app_);
    app_->add_option("--run-dir", run_dir_, "run directory: config.json, metrics.jsonl, checkpoints/")
        ->capture_default_str();
    app_->add_flag("--resume", resume_, "continue the run in --run-dir from its latest checkpoint");
    app_->add_option("--threads", threads_, "worker threads (0: all cores)")->capture_default_str();
    app_->add_option("--learner", learner_, "dads (ROEL) or es (original POET, extrinsic return)")
        ->capture_default_str();
    app_->add_option("--seed", poet_.seed, "master seed")->capture_default_str();
    add_poet_options(*app_, poet_);
    dads_.add_options(*app_);
  }
  CLI::App* app() const noexcept { return app_; }

  /// Throws roel::Error naming the first setting out of range (for a new run).
  void settings_check() const {
    if (learner_ != "dads" && learner_ != "es")
      throw Error::invalid("roel train", "learner", learner_, "'dads' or 'es'");
    poet_.validate("roel train settings");
    dads_.learner_config("roel train settings");
  }

  int run() {
    io::apply_toml_config(*app_);
    if (!resume_) settings_check();
    ThreadExecutor executor(threads_);
    const auto start = std::chrono::steady_clock::now();
    const std::filesystem::path dir(run_dir_);
    std::string learner = learner_;
    if (resume_) learner = RunDirectory(dir).read_config().value("learner", std::string("dads"));
    if (learner == "dads") {
      DadsSettings dads = dads_;
      if (resume_) dads = DadsSettings::from_json(RunDirectory(dir).read_config().at("dads"), (dir / "config.json").string());
      auto agent = dads.make_learner<BipedalWalker>(poet_.seed);
      auto poet = resume_ ? ROEL<>::resume(dir, agent, executor, extend_iterations())
                          : ROEL<>(checked(poet_), TerrainEncoding::flat(), agent, executor);
      announce("ROEL (POET + DADS)", poet.config(), poet.iteration(), executor.workers());
      poet.run(dir, {{"command", "train"}, {"learner", "dads"}, {"dads", dads.to_json()}});
      summary(poet, dir, start);
    } else {
      PoetConfig c = resume_ ? poet_ : original_poet_with_overrides();
      Rng init = Rng::stream(c.seed, {0}, Purpose::initialization);
      rl::EsLearner<BipedalWalker> agent(rl::EsConfig{}, init);
      auto poet = resume_ ? OriginalPOET<>::resume(dir, agent, executor, extend_iterations())
                          : OriginalPOET<>(checked(c), TerrainEncoding::flat(), agent, executor);
      announce("original POET (ES)", poet.config(), poet.iteration(), executor.workers());
      poet.run(dir, {{"command", "train"}, {"learner", "es"}});
      summary(poet, dir, start);
    }
    return 0;
  }

 private:
  int extend_iterations() const { return app_->count("--poet.iterations") > 0 ? poet_.iterations : 0; }

  static PoetConfig checked(const PoetConfig& c) {
    c.validate("roel train settings");
    return c;
  }

  // Original POET's thresholds are on extrinsic return (poet.md); options given explicitly
  // (flag or config file) still override them.
  PoetConfig original_poet_with_overrides() const {
    PoetConfig c = PoetConfig::original_poet();
    auto take = [&](const char* option, auto member) {
      if (app_->count(option) > 0) c.*member = poet_.*member;
    };
    c.seed = poet_.seed;
    take("--poet.iterations", &PoetConfig::iterations);
    take("--poet.capacity", &PoetConfig::capacity);
    take("--poet.training_steps_per_iteration", &PoetConfig::training_steps_per_iteration);
    take("--poet.reproduce_every", &PoetConfig::reproduce_every);
    take("--poet.transfer_every", &PoetConfig::transfer_every);
    take("--poet.children_per_parent", &PoetConfig::children_per_parent);
    take("--poet.max_admitted", &PoetConfig::max_admitted);
    take("--poet.reproduction_threshold", &PoetConfig::reproduction_threshold);
    take("--poet.mc_lower", &PoetConfig::mc_lower);
    take("--poet.mc_upper", &PoetConfig::mc_upper);
    take("--poet.novelty_k", &PoetConfig::novelty_k);
    take("--poet.transfer_window", &PoetConfig::transfer_window);
    take("--poet.max_mutation_attempts", &PoetConfig::max_mutation_attempts);
    return c;
  }

  void announce(const char* what, const PoetConfig& c, int iteration, std::size_t workers) const {
    std::printf("%s on BipedalWalker: %s iteration %d of %d, %d training steps per pair, %zu threads\n", what,
                resume_ ? "resuming at" : "starting at", iteration, c.iterations, c.training_steps_per_iteration,
                workers);
    std::fflush(stdout);
  }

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
  PoetConfig poet_;
  DadsSettings dads_;
  std::string run_dir_ = "runs/roel";
  std::string learner_ = "dads";
  bool resume_ = false;
  std::size_t threads_ = 0;
};

}  // namespace roel::cli
