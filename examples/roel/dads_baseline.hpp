#pragma once
// `roel dads` — the paper's baselines: DADS on gym's normal walker (a new terrain each episode,
// as gym draws it), and with --domain-randomization DADS-DR, whose encoding is drawn per
// episode from the region a ROEL run visited (envs/domain_randomization.hpp).
//
// The run is a roel::run::LearnerRun: chunks of --checkpoint-every DADS steps (40, a POET
// iteration's training), each with fresh episodes and its own rng stream, a checkpoint after
// each, so a resumed run equals an uninterrupted one.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include <roel/envs/domain_randomization.hpp>
#include <roel/exec/lanes.hpp>
#include <roel/io/run_directory.hpp>
#include <roel/run/learner_run.hpp>

#include "runs.hpp"
#include "settings.hpp"
#include "subcommand.hpp"
#include "toml_config.hpp"

namespace roel::cli {

class DadsCommand {
 public:
  void add(CLI::App& root) {
    app_ = root.add_subcommand("dads", "the DADS baseline on the normal walker; --domain-randomization for DADS-DR");
    app_->footer("The learner settings are ROEL's inner loop (the paper trains its baseline the same way).");
    add_toml_config(*app_);
    app_->add_option("--run-dir", run_dir_, "run directory: config.json, metrics.jsonl, checkpoints/")
        ->capture_default_str();
    app_->add_option("--steps", steps_, "DADS training steps (each: collect, dynamics, SAC updates)")
        ->capture_default_str();
    app_->add_option("--checkpoint-steps", checkpoint_steps_,
                     "also checkpoint every N steps inside a chunk (1: a stop loses at most the step under way; "
                     "0: at chunk ends only); results do not depend on it")
        ->capture_default_str();
    app_->add_option("--checkpoint-every", checkpoint_every_, "DADS steps per chunk: one metrics line and checkpoint")
        ->capture_default_str();
    app_->add_option("--seed", seed_, "master seed")->capture_default_str();
    app_->add_option("--threads", threads_,
                     "lanes of the one learner's job (0: all cores); results do not depend on it")
        ->capture_default_str();
    app_->add_flag("--resume", resume_, "continue the run in --run-dir (its own settings; --steps may extend it)");
    app_->add_option("--encoding", encoding_, "training encoding: normal, flat, hardcore, out_of_sample or JSON")
        ->capture_default_str();
    app_->add_flag("--domain-randomization", domain_randomization_,
                   "DADS-DR: draw the encoding per episode from the region the --from-run ROEL run visited");
    app_->add_option("--from-run", from_run_, "the ROEL run whose visited encodings DADS-DR randomizes over");
    add_dads_options(*app_, dads_);
  }
  CLI::App* app() const noexcept { return app_; }

  /// Throws roel::Error naming the first setting out of range (for a new run).
  void settings_check() const {
    if (checkpoint_every_ <= 0)
      throw Error::invalid("roel dads", "checkpoint-every", checkpoint_every_, "a positive number of steps");
    if (steps_ <= 0) throw Error::invalid("roel dads", "steps", steps_, "a positive number of steps");
    dads_.learner_config("roel dads settings");
  }

  /// `on_chunk` sees each chunk's metrics line (the progress line is printed without it).
  int run(const ProgressCallback& on_chunk = {}) {
    apply_toml_config(*app_);
    exec::LanePool lanes(threads_ == 0 ? std::max(1u, std::thread::hardware_concurrency()) : threads_);
    if (resume_ && app_->count("--steps") > 0 && steps_ <= 0)  // a new run's check is settings_check()
      throw Error::invalid("roel dads", "steps", steps_, "a positive number of steps");
    return train(lanes, resume_ ? std::optional<int>(app_->count("--steps") > 0 ? steps_ : 0) : std::nullopt, on_chunk);
  }

  /// A chunk's metrics line in a few words, for progress lines.
  static std::string chunk_status(const nlohmann::json& line) {
    char status[160];
    std::snprintf(status, sizeof status, "dynamics loss %.3f, intrinsic reward %.3f, alpha %.3f",
                  line.value("dynamics_loss", 0.0), line.value("intrinsic_reward", 0.0), line.value("alpha", 0.0));
    return status;
  }

  /// The run's settings as config.json stores them (a new run): learner, region, chunking.
  nlohmann::json new_run_config() const {
    settings_check();
    nlohmann::json config{{"command", "dads"}, {"dads", dads_.to_json()}};
    envs::EncodingRegion region;
    if (domain_randomization_) {
      if (from_run_.empty())
        throw Error::invalid("roel dads", "from-run", "(none)", "the ROEL run directory DADS-DR randomizes over");
      const auto visited = visited_encodings(from_run_);
      region = envs::EncodingRegion::spanned_by(visited);
      config["domain_randomization"] = {
          {"from_run", from_run_}, {"visited", visited.size()}, {"region", region.to_json()}};
    } else {
      const envs::TerrainEncoding e = parse_encoding(encoding_, "roel dads --encoding");
      region = envs::EncodingRegion::spanned_by(std::span<const envs::TerrainEncoding>(&e, 1));
      config["domain_randomization"] = nullptr;
      config["encoding"] = e.to_json_object();
    }
    config["region"] = region.to_json();
    return config;
  }
  run::LearnerRunConfig run_config() const { return {seed_, steps_, checkpoint_every_}; }

  /// Trains (a new run, or `resume_steps`: resume, extending to that many steps when > 0) with
  /// `lanes` for the one learner's job. `on_chunk` sees each chunk's metrics line.
  int train(exec::LanePool& lanes, std::optional<int> resume_steps, const ProgressCallback& on_chunk = {}) const {
    const std::filesystem::path dir(run_dir_);
    auto run = open(dir, resume_steps);
    const nlohmann::json config = run.directory().read_config();
    const std::string where = run.directory().config_path().string();
    envs::DomainRandomizedWalker env(envs::EncodingRegion::from_json(config.at("region"), where));
    const std::string label = config.at("domain_randomization").is_null() ? "DADS" : "DADS-DR";
    std::printf("%s on BipedalWalker: step %d of %d, %d environment steps each, checkpoint every %d\n", label.c_str(),
                run.steps_done(), run.config().steps, run.agent().config().agent.collect_steps, run.config().chunk);
    std::fflush(stdout);
    // One learner, one job: its lanes (exec/lanes.hpp) are all the cores there are.
    const exec::LaneScope lane_scope(&lanes);
    const double seconds = run_reporting(run, env, on_chunk, chunk_status, checkpoint_steps_);
    std::printf("\n%s: %d DADS steps done (%.1f s this session)\n", label.c_str(), run.steps_done(), seconds);
    std::printf("outputs: %s/config.json, %s/metrics.jsonl, %s/checkpoints/\n", dir.c_str(), dir.c_str(), dir.c_str());
    std::printf("next: roel eval --run-dir %s\n", dir.c_str());
    return 0;
  }

  std::string run_dir_ = "runs/dads";
  int steps_ = 5600;  // paper A.2: "The baseline is trained for 5600 steps"
  int checkpoint_every_ = 40;
  int checkpoint_steps_ = 1;
  std::uint64_t seed_ = 0;
  bool resume_ = false;
  std::string encoding_ = "normal";
  bool domain_randomization_ = false;
  std::string from_run_;
  std::size_t threads_ = 0;
  DadsSettings dads_;

 private:
  using Run = run::LearnerRun<envs::DomainRandomizedWalker, dads::DadsLearner<envs::DomainRandomizedWalker>>;

  Run open(const std::filesystem::path& dir, std::optional<int> resume_steps) const {
    if (!resume_steps) {
      const nlohmann::json config = new_run_config();
      return Run::create(dir, run_config(), dads_.make_learner<envs::DomainRandomizedWalker>(seed_), config);
    }
    io::RunDirectory existing(dir);
    const nlohmann::json config = existing.read_config();
    const std::string where = existing.config_path().string();
    if (config.value("command", std::string()) != "dads")
      throw Error::invalid(where, "command", config.value("command", std::string()),
                           "'dads' (resume a ROEL run with `roel train --resume`)");
    const DadsSettings dads = DadsSettings::from_json(config.at("dads"), where);
    const auto run_settings = run::LearnerRunConfig::from_json(config.value("run", nlohmann::json()), where);
    return Run::resume(dir, dads.make_learner<envs::DomainRandomizedWalker>(run_settings.seed), *resume_steps);
  }

  CLI::App* app_ = nullptr;
};

}  // namespace roel::cli
