#pragma once
// `roel dads` — the paper's baselines: DADS on gym's normal walker (a new terrain each episode,
// as gym draws it), and with --domain-randomization DADS-DR, whose encoding is drawn per
// episode from the region a ROEL run visited (envs/domain_randomization.hpp).
//
// Training runs in chunks of --checkpoint-every DADS steps; each chunk starts fresh episodes
// and draws from its own rng stream, so a resumed run equals an uninterrupted one.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include <roel/core/progress.hpp>
#include <roel/envs/domain_randomization.hpp>
#include <roel/exec/lanes.hpp>
#include <roel/io/toml_config.hpp>
#include <roel/poet/run_directory.hpp>

#include "runs.hpp"
#include "settings.hpp"

namespace roel::cli {

class DadsCommand {
 public:
  void add(CLI::App& root) {
    app_ = root.add_subcommand("dads", "the DADS baseline on the normal walker; --domain-randomization for DADS-DR");
    app_->footer("The learner settings are ROEL's inner loop (the paper trains its baseline the same way).");
    io::add_toml_config(*app_);
    app_->add_option("--run-dir", run_dir_, "run directory: config.json, metrics.jsonl, checkpoints/")
        ->capture_default_str();
    app_->add_option("--steps", steps_, "DADS training steps (each: collect, dynamics, SAC updates)")
        ->capture_default_str();
    app_->add_option("--checkpoint-every", checkpoint_every_, "DADS steps per chunk: one metrics line and checkpoint")
        ->capture_default_str();
    app_->add_option("--seed", seed_, "master seed")->capture_default_str();
    app_->add_option("--threads", threads_, "lanes of the one learner's job (0: all cores); results do not depend on it")
        ->capture_default_str();
    app_->add_flag("--resume", resume_, "continue the run in --run-dir (its own settings; --steps may extend it)");
    app_->add_option("--encoding", encoding_, "training encoding: normal, flat, hardcore, out_of_sample or JSON")
        ->capture_default_str();
    app_->add_flag("--domain-randomization", domain_randomization_,
                   "DADS-DR: draw the encoding per episode from the region the --from-run ROEL run visited");
    app_->add_option("--from-run", from_run_, "the ROEL run whose visited encodings DADS-DR randomizes over");
    dads_.add_options(*app_);
  }
  CLI::App* app() const noexcept { return app_; }

  /// Throws roel::Error naming the first setting out of range (for a new run).
  void settings_check() const {
    if (checkpoint_every_ <= 0)
      throw Error::invalid("roel dads", "checkpoint-every", checkpoint_every_, "a positive number of steps");
    if (steps_ <= 0) throw Error::invalid("roel dads", "steps", steps_, "a positive number of steps");
    dads_.learner_config("roel dads settings");
  }

  int run() {
    io::apply_toml_config(*app_);
    const std::filesystem::path dir(run_dir_);
    RunDirectory run(dir);
    nlohmann::json config;
    if (resume_) {
      config = run.read_config();
      if (config.value("command", std::string()) != "dads")
        throw Error::invalid(run.config_path().string(), "command", config.value("command", std::string()),
                             "'dads' (resume a ROEL run with `roel train --resume`)");
      if (app_->count("--steps") > 0) config["steps"] = steps_;
    } else {
      settings_check();
      config = {{"command", "dads"},         {"dads", dads_.to_json()}, {"seed", seed_},
                {"steps", steps_},           {"checkpoint_every", checkpoint_every_}};
      EncodingRegion region;
      if (domain_randomization_) {
        if (from_run_.empty())
          throw Error::invalid("roel dads", "from-run", "(none)", "the ROEL run directory DADS-DR randomizes over");
        const auto visited = visited_encodings(from_run_);
        region = EncodingRegion::spanned_by(visited);
        config["domain_randomization"] = {{"from_run", from_run_}, {"visited", visited.size()}, {"region", region.to_json()}};
      } else {
        const TerrainEncoding e = parse_encoding(encoding_, "roel dads --encoding");
        region = EncodingRegion::spanned_by(std::span<const TerrainEncoding>(&e, 1));
        config["domain_randomization"] = nullptr;
        config["encoding"] = e.to_json_object();
      }
      config["region"] = region.to_json();
      run.create(config);
    }
    const std::string where = run.config_path().string();
    const DadsSettings dads = DadsSettings::from_json(config.at("dads"), where);
    const std::uint64_t seed = config.at("seed").get<std::uint64_t>();
    const int steps = config.at("steps").get<int>();
    const int chunk = config.at("checkpoint_every").get<int>();
    DomainRandomizedWalker env(EncodingRegion::from_json(config.at("region"), where));
    auto agent = dads.make_learner<DomainRandomizedWalker>(seed);
    int done = 0;
    if (const auto checkpoint = run.read_latest_checkpoint()) {
      agent.load(checkpoint->agents, "agent");
      done = checkpoint->state.at("steps_done").get<int>();
      run.truncate_metrics_after(done);
    }
    const std::string label = config.at("domain_randomization").is_null() ? "DADS" : "DADS-DR";
    std::printf("%s on BipedalWalker: step %d of %d, %d environment steps each, checkpoint every %d\n", label.c_str(),
                done, steps, dads.collect_steps, chunk);
    std::fflush(stdout);
    // One learner, one job: its lanes (exec/lanes.hpp) are all the cores there are.
    exec::LanePool lanes(threads_ == 0 ? std::max(1u, std::thread::hardware_concurrency()) : threads_);
    const exec::LaneScope lane_scope(&lanes);
    const auto start = std::chrono::steady_clock::now();
    Progress progress(steps, done);
    while (done < steps) {
      const int n = std::min(chunk, steps - done);
      Rng rng = Rng::stream(seed, {static_cast<std::uint64_t>(done)}, Purpose::training);
      agent.agent().end_episode();
      double loss = 0.0, returns = 0.0, reward = 0.0;
      int episodes = 0;
      for (int s = 0; s < n; ++s) {
        const auto report = agent.train_step(env, rng);
        loss += report.dynamics_loss;
        reward += report.last_update.mean_reward;
        if (report.collection.episodes_finished > 0) {
          returns += report.collection.mean_episode_return * report.collection.episodes_finished;
          episodes += report.collection.episodes_finished;
        }
      }
      done += n;
      nlohmann::json line{{"iteration", done},
                          {"steps_done", done},
                          {"environment_steps", agent.agent().environment_steps()},
                          {"dynamics_loss", loss / n},
                          {"intrinsic_reward", reward / n},
                          {"episodes", episodes},
                          {"mean_episode_return", episodes > 0 ? nlohmann::json(returns / episodes) : nlohmann::json()}};
      nlohmann::json faults = nlohmann::json::array();  // detected and rolled back (docs/reliability.md)
      for (const auto& fault : agent.take_numerical_faults()) faults.push_back(fault.to_json());
      if (!faults.empty()) line["numerical_faults"] = faults;
      run.append_metrics(line);
      io::TensorFile agents;
      agent.save(agents, "agent");
      run.write_checkpoint(done, {{"steps_done", done}}, agents);
      char status[160];
      std::snprintf(status, sizeof status, "dynamics loss %.3f, intrinsic reward %.3f, %d episodes", loss / n,
                    reward / n, episodes);
      progress.update(done, status);
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("\n%s: %d DADS steps done (%.1f s this session)\n", label.c_str(), done, seconds);
    std::printf("outputs: %s/config.json, %s/metrics.jsonl, %s/checkpoints/\n", dir.c_str(), dir.c_str(), dir.c_str());
    std::printf("next: roel eval --run-dir %s\n", dir.c_str());
    return 0;
  }

 private:
  CLI::App* app_ = nullptr;
  DadsSettings dads_;
  std::string run_dir_ = "runs/dads";
  int steps_ = 960;  // the paper's one-pair budget: 24 iterations × 40 steps
  int checkpoint_every_ = 10;
  std::uint64_t seed_ = 0;
  bool resume_ = false;
  std::string encoding_ = "normal";
  bool domain_randomization_ = false;
  std::string from_run_;
  std::size_t threads_ = 0;
};

}  // namespace roel::cli
