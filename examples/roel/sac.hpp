#pragma once
// `roel sac` — SAC on the walker's extrinsic reward: from scratch (the baseline every skill is
// measured against), or fine-tuning one skill of a trained ROEL or DADS run (--from-run,
// --skill: the skill's actor with z fixed, fresh critics). gym's normal walker by default: a
// new terrain each episode, gym's time limit (1600 steps; 2000 on hardcore).
//
// The settings are Stable-Baselines3 zoo's tuned SAC for BipedalWalker-v3 (hyperparams/sac.yml):
// (400, 300) networks, learning rate 7.3e-4, replay 300k, batch 256, γ 0.98, τ 0.02, 64
// environment steps then 64 updates, 10k random steps before the first update, learned α from 1
// with target entropy −|A|. Not carried over: zoo's gSDE exploration (state-dependent noise);
// roel's SAC explores with its Gaussian policy as SAC's paper does.
//
// The run is a roel::run::LearnerRun whose chunks are the learning curve's points: every
// --eval-every environment steps the deterministic policy plays --eval-episodes episodes on
// fresh terrains, recorded in the chunk's metrics line (episodes go on across chunks, as if no
// one had looked). At the end, --final-episodes episodes give the run's return. A resumed run
// equals an uninterrupted one.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/envs/domain_randomization.hpp>
#include <roel/eval/skill_rollouts.hpp>
#include <roel/eval/skill_selection.hpp>
#include <roel/exec/lanes.hpp>
#include <roel/io/atomic_file.hpp>
#include <roel/rl/sac_learner.hpp>
#include <roel/run/learner_run.hpp>

#include "plots.hpp"
#include "runs.hpp"
#include "settings.hpp"
#include "subcommand.hpp"
#include "toml_config.hpp"

namespace roel::cli {

/// SAC on the extrinsic reward, as options `--sac.<key>`; defaults: SB3 zoo, BipedalWalker-v3.
struct SacSettings {
  std::vector<int> hidden{400, 300};  ///< actor and critics (fine-tuning: the skill's networks)
  double learning_rate = 7.3e-4;      ///< actor, critics and α
  int buffer_size = 300000;
  int batch_size = 256;
  double gamma = 0.98;
  double tau = 0.02;
  int train_freq = 64;          ///< environment steps per training step
  int gradient_steps = 64;      ///< SAC updates per training step
  int learning_starts = 10000;  ///< environment steps before the first update (random actions from scratch)
  double alpha = 1.0;           ///< entropy temperature, its initial value when learned (SB3 'auto': 1)
  bool learn_alpha = true;
  double target_entropy = -4.0;  ///< −|A|
  double reward_scale = 1.0;
  nn::Precision precision = nn::Precision::fp32;  ///< the networks' products: fp32 or bf16 (fp32 accumulation)

  template <class F>
  static void for_each_setting(F&& f) {
    f("hidden", &SacSettings::hidden,
      "hidden widths of actor and critics (SB3 zoo: 400 300; fine-tuning: the skill's)");
    f("learning_rate", &SacSettings::learning_rate, "Adam learning rate of actor, critics and alpha (SB3 zoo: 7.3e-4)");
    f("buffer_size", &SacSettings::buffer_size, "replay buffer transitions (SB3 zoo: 300000)");
    f("batch_size", &SacSettings::batch_size, "minibatch size (SB3 zoo: 256)");
    f("gamma", &SacSettings::gamma, "discount (SB3 zoo: 0.98)");
    f("tau", &SacSettings::tau, "Polyak rate of the target critics (SB3 zoo: 0.02)");
    f("train_freq", &SacSettings::train_freq, "environment steps per training step (SB3 zoo: 64)");
    f("gradient_steps", &SacSettings::gradient_steps, "SAC updates per training step (SB3 zoo: 64)");
    f("learning_starts", &SacSettings::learning_starts,
      "environment steps before the first update; from scratch they take uniform random actions (SB3 zoo: 10000)");
    f("alpha", &SacSettings::alpha, "entropy temperature, its initial value when learned (SB3 'auto': 1)");
    f("learn_alpha", &SacSettings::learn_alpha, "tune alpha towards target_entropy (SB3 'auto') or keep it fixed");
    f("target_entropy", &SacSettings::target_entropy, "target entropy of learned alpha (SB3: -|A| = -4)");
    f("reward_scale", &SacSettings::reward_scale, "reward scale in the TD target (SB3: 1)");
    f("precision", &SacSettings::precision,
      "the networks' products: fp32 (paper) or bf16 with fp32 accumulation (CPUs with AVX512_BF16)");
  }

  /// The learner configuration; `fine_tuning`: no random warm-up (acting starts from the skill).
  rl::SacLearnerConfig learner_config(const std::string& where, bool fine_tuning = false) const {
    if (learning_starts < 0) throw Error::invalid(where, "sac.learning_starts", learning_starts, "0 or more");
    rl::SacLearnerConfig c;
    c.sac.actor_hidden = c.sac.critic_hidden = hidden;
    c.sac.actor_learning_rate = c.sac.critic_learning_rate = c.sac.alpha_learning_rate = learning_rate;
    c.sac.batch_size = batch_size;
    c.sac.discount = gamma;
    c.sac.target_update_rate = tau;
    c.sac.alpha = alpha;
    c.sac.learn_alpha = learn_alpha;
    c.sac.target_entropy = target_entropy;
    c.sac.reward_scale = reward_scale;
    c.sac.precision = precision;
    c.collect_steps = train_freq;
    c.gradient_steps = gradient_steps;
    c.replay_capacity = buffer_size;
    c.warmup_steps = fine_tuning ? 0 : learning_starts;
    c.update_after_steps = learning_starts;
    try {
      c.validate();
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    }
    return c;
  }
  void validate(const std::string& where) const { learner_config(where); }
};

class SacCommand {
 public:
  /// SAC on the extrinsic reward with a fixed skill input: none from scratch, the chosen
  /// skill's one-hot when fine-tuning.
  using Learner = rl::SacLearner<envs::DomainRandomizedWalker, rl::ExtrinsicReward, eval::FixedSkill>;
  using Run = run::LearnerRun<envs::DomainRandomizedWalker, Learner>;

  void add(CLI::App& root) {
    app_ = root.add_subcommand("sac", "SAC on the extrinsic reward: from scratch, or fine-tuning a skill (--from-run)");
    app_->footer(
        "Defaults: Stable-Baselines3 zoo's SAC for BipedalWalker-v3 on gym's normal walker "
        "(500k steps; goal: mean return >= 300).");
    add_toml_config(*app_);
    app_->add_option("--run-dir", run_dir_,
                     "run directory: config.json, metrics.jsonl, checkpoints/, curve, evaluation")
        ->capture_default_str();
    app_->add_option("--steps", steps_, "environment steps in all")->capture_default_str();
    app_->add_option("--eval-every", eval_every_,
                     "environment steps between learning-curve evaluations (and checkpoints)")
        ->capture_default_str();
    app_->add_option("--eval-episodes", eval_episodes_, "episodes per learning-curve point")->capture_default_str();
    app_->add_option("--final-episodes", final_episodes_, "episodes of the final evaluation")->capture_default_str();
    app_->add_option("--encoding", encoding_,
                     "terrain: normal, flat, hardcore, out_of_sample or JSON (new terrain each episode)")
        ->capture_default_str();
    app_->add_option("--episode-steps", episode_steps_, "time limit (0: gym's, 2000 on hardcore, else 1600)")
        ->capture_default_str();
    app_->add_option("--seed", seed_, "master seed")->capture_default_str();
    app_->add_option("--threads", threads_,
                     "lanes (critics, evaluation episodes; 0: all cores); results do not depend on it")
        ->capture_default_str();
    app_->add_flag("--resume", resume_, "continue the run in --run-dir (its own settings; --steps may extend it)");
    app_->add_option("--from-run", from_run_, "fine-tune a skill of this ROEL or DADS run (or models/ entry)");
    app_->add_option("--pair", pair_, "ROEL: the active pair whose skill is fine-tuned (default: the oldest)");
    app_->add_option("--skill", skill_, "the skill to fine-tune (see `roel select --task extrinsic`)");
    add_setting_options(*app_, sac_, "sac");
  }
  CLI::App* app() const noexcept { return app_; }

  int run(const ProgressCallback& on_chunk = {}) {
    apply_toml_config(*app_);
    exec::LanePool lanes(threads_ == 0 ? std::max(1u, std::thread::hardware_concurrency()) : threads_);
    const exec::LaneScope lane_scope(&lanes);
    const std::filesystem::path dir(run_dir_);
    Run run = resume_ ? resume(dir) : create(dir);
    const nlohmann::json config = run.directory().read_config();
    const std::string where = run.directory().config_path().string();
    const Evaluation evaluation = Evaluation::from_config(config, where);
    const std::string label = config.at("fine_tune").is_null() ? "SAC" : "SAC fine-tuning";
    envs::DomainRandomizedWalker env = evaluation.walker();
    run.set_chunk_evaluation([&](const Learner& agent, int done) {
      return evaluation.evaluate(agent, run.config().seed, {static_cast<std::uint64_t>(done), 0}, evaluation.episodes);
    });
    const int per_step = run.agent().config().collect_steps;
    std::printf("%s on BipedalWalker (%s): %lld of %lld environment steps, evaluation every %d\n", label.c_str(),
                evaluation.encoding.name().c_str(), static_cast<long long>(run.steps_done()) * per_step,
                static_cast<long long>(run.config().steps) * per_step, run.config().chunk * per_step);
    std::fflush(stdout);
    // A replay buffer of 300k transitions: checkpoints at chunk ends only (checkpoint_every 0).
    const double seconds = run_reporting(run, env, on_chunk, chunk_status, /*checkpoint_every=*/0);

    // The run's outputs, remade from its files whenever it ends (so also by a --resume of a finished run).
    const std::vector<nlohmann::json> lines = run.directory().read_metrics();
    const nlohmann::json final_eval = evaluation.evaluate(
        run.agent(), run.config().seed, {static_cast<std::uint64_t>(run.steps_done()), 1}, evaluation.final_episodes);
    nlohmann::json result{{"label", label},
                          {"environment_steps", run.agent().environment_steps()},
                          {"encoding", evaluation.encoding.to_json_object()},
                          {"episode_steps", evaluation.episode_steps},
                          {"final", final_eval},
                          {"thresholds", thresholds(lines)}};
    io::write_file_atomically(dir / "evaluation.json", result.dump(2) + "\n");
    write_curve(dir, lines, label);
    run.agent().sac().save(dir / "policy");
    std::printf("\n%s: %lld environment steps (%.1f s this session); final return %.1f ± %.1f over %d episodes\n",
                label.c_str(), static_cast<long long>(run.agent().environment_steps()), seconds,
                final_eval.at("mean_return").get<double>(), final_eval.at("sd_return").get<double>(),
                evaluation.final_episodes);
    std::printf(
        "outputs: %s/{evaluation.json, curve.csv, curve.png, policy/sac.safetensors, metrics.jsonl, checkpoints/}\n",
        dir.c_str());
    return 0;
  }

  /// A chunk's metrics line in a few words, for progress lines.
  static std::string chunk_status(const nlohmann::json& line) {
    char status[200];
    const auto& e = line.value("evaluation", nlohmann::json::object());
    std::snprintf(status, sizeof status, "%lld env steps: evaluation return %.1f ± %.1f, alpha %.3f",
                  static_cast<long long>(line.value("environment_steps", std::int64_t{0})), e.value("mean_return", 0.0),
                  e.value("sd_return", 0.0), line.value("alpha", 0.0));
    return status;
  }

  /// Per threshold (0, 100, 200, 300): the environment steps of the first learning-curve
  /// point whose mean evaluation return reached it (null: not reached).
  static nlohmann::json thresholds(const std::vector<nlohmann::json>& lines) {
    nlohmann::json out = nlohmann::json::object();
    for (int threshold : {0, 100, 200, 300}) {
      nlohmann::json reached;
      for (const auto& line : lines)
        if (line.contains("evaluation") && line.at("evaluation").at("mean_return").get<double>() >= threshold) {
          reached = line.at("environment_steps");
          break;
        }
      out[std::to_string(threshold)] = reached;
    }
    return out;
  }

  std::string run_dir_ = "runs/sac";
  std::int64_t steps_ = 500000;  // SB3 zoo's n_timesteps for BipedalWalker-v3
  int eval_every_ = 10000;
  int eval_episodes_ = 10;
  int final_episodes_ = 100;
  std::string encoding_ = "normal";
  int episode_steps_ = 0;
  std::uint64_t seed_ = 0;
  std::size_t threads_ = 0;
  bool resume_ = false;
  std::string from_run_;
  std::optional<std::uint64_t> pair_;
  std::optional<int> skill_;
  SacSettings sac_;

 private:
  /// Where and how the policy is evaluated: the terrain region and time limit training uses.
  struct Evaluation {
    envs::TerrainEncoding encoding;
    int episode_steps = 1600;
    int episodes = 10;
    int final_episodes = 100;

    static Evaluation from_config(const nlohmann::json& config, const std::string& where) {
      try {
        Evaluation e;
        e.encoding = envs::TerrainEncoding::from_json_object(config.at("encoding"));
        e.episode_steps = config.at("episode_steps").get<int>();
        e.episodes = config.at("evaluation").at("episodes").get<int>();
        e.final_episodes = config.at("evaluation").at("final_episodes").get<int>();
        return e;
      } catch (const nlohmann::json::exception& ex) {
        throw Error(where + ": malformed SAC run settings (encoding, episode_steps, evaluation): " + ex.what());
      }
    }
    envs::DomainRandomizedWalker walker() const {
      return envs::DomainRandomizedWalker(
          envs::EncodingRegion::spanned_by(std::span<const envs::TerrainEncoding>(&encoding, 1)),
          envs::BipedalWalkerOptions{episode_steps, std::nullopt});
    }
    /// `count` episodes of the deterministic policy, episode i on a fresh walker from stream
    /// (seed, {ids..., i}): the same terrains for every run of one seed, whatever the lanes.
    nlohmann::json evaluate(const Learner& agent, std::uint64_t seed, std::array<std::uint64_t, 2> ids,
                            int count) const {
      std::vector<double> returns(static_cast<std::size_t>(count));
      exec::for_each_task(returns.size(), [&](std::size_t i, std::size_t) {
        envs::DomainRandomizedWalker env = walker();
        Rng rng = Rng::stream(seed, {ids[0], ids[1], static_cast<std::uint64_t>(i)}, Purpose::evaluation);
        returns[i] = agent.episode_return(env, rng);
      });
      double mean = 0.0, square = 0.0;
      for (double r : returns) mean += r;
      mean /= count;
      for (double r : returns) square += (r - mean) * (r - mean);
      const double sd = count > 1 ? std::sqrt(square / (count - 1)) : 0.0;
      return {{"episodes", count}, {"mean_return", mean}, {"sd_return", sd}, {"returns", returns}};
    }
  };

  void check_new_run() const {
    if (steps_ <= 0) throw Error::invalid("roel sac", "steps", steps_, "a positive number of environment steps");
    if (eval_every_ <= 0)
      throw Error::invalid("roel sac", "eval-every", eval_every_, "a positive number of environment steps");
    if (eval_episodes_ <= 0) throw Error::invalid("roel sac", "eval-episodes", eval_episodes_, "a positive count");
    if (final_episodes_ <= 0) throw Error::invalid("roel sac", "final-episodes", final_episodes_, "a positive count");
    if (episode_steps_ < 0)
      throw Error::invalid("roel sac", "episode-steps", episode_steps_, "0 (gym's) or a positive limit");
    if ((skill_ || pair_) && from_run_.empty())
      throw Error::invalid("roel sac", "from-run", "(none)", "the trained run whose --skill is fine-tuned");
    if (!from_run_.empty() && !skill_)
      throw Error::invalid("roel sac", "skill", "(none)", "the skill of --from-run to fine-tune");
  }

  Run create(const std::filesystem::path& dir) const {
    check_new_run();
    const envs::TerrainEncoding encoding = parse_encoding(encoding_, "roel sac --encoding");
    const int limit = episode_steps_ > 0 ? episode_steps_ : encoding == envs::TerrainEncoding::hardcore() ? 2000 : 1600;
    const bool fine_tuning = !from_run_.empty();
    SacSettings settings = sac_;
    nlohmann::json fine_tune;
    std::optional<TrainedRun> source;
    std::optional<WalkerAgent> source_agent;
    if (fine_tuning) {
      source = open_run(from_run_);
      std::uint64_t pair_used = 0;
      source_agent = load_agent(*source, pair_, &pair_used);
      eval::one_hot_skill(*skill_, source->dads.skills);  // range check
      settings.hidden = source->dads.hidden;              // the skill's networks
      fine_tune = {
          {"from_run", from_run_}, {"kind", source->label}, {"skill", *skill_}, {"skills", source->dads.skills}};
      if (source->label == "ROEL") fine_tune["pair"] = pair_used;
    }
    const rl::SacLearnerConfig learner_config = settings.learner_config("roel sac settings", fine_tuning);
    Rng init = Rng::stream(seed_, {0}, Purpose::initialization);
    Learner learner = fine_tuning ? eval::fine_tuning_learner<envs::DomainRandomizedWalker>(
                                        source_agent->agent().sac(), eval::one_hot_skill(*skill_, source->dads.skills),
                                        learner_config, init)
                                  : Learner(learner_config, init, rl::ExtrinsicReward{}, eval::FixedSkill{Vector()});
    const int per_step = settings.train_freq;
    run::LearnerRunConfig run_config;
    run_config.seed = seed_;
    run_config.steps = static_cast<int>((steps_ + per_step - 1) / per_step);
    run_config.chunk = std::max(1, eval_every_ / per_step);
    run_config.episodes_span_chunks = true;
    const nlohmann::json config{{"command", "sac"},
                                {"sac", settings_to_json(settings)},
                                {"encoding", encoding.to_json_object()},
                                {"episode_steps", limit},
                                {"evaluation", {{"episodes", eval_episodes_}, {"final_episodes", final_episodes_}}},
                                {"fine_tune", fine_tune}};
    return Run::create(dir, run_config, std::move(learner), config);
  }

  Run resume(const std::filesystem::path& dir) const {
    io::RunDirectory existing(dir);
    if (!std::filesystem::exists(existing.config_path()))
      throw Error(dir.string() + ": holds no run to resume (no config.json); start a new run there");
    const nlohmann::json config = existing.read_config();
    const std::string where = existing.config_path().string();
    if (config.value("command", std::string()) != "sac")
      throw Error::invalid(where, "command", config.value("command", std::string()),
                           "'sac' (a run made by `roel sac`)");
    const auto settings = settings_from_json<SacSettings>(config.at("sac"), where, "sac");
    const nlohmann::json& fine_tune = config.at("fine_tune");
    Vector skill;
    if (!fine_tune.is_null())
      skill = eval::one_hot_skill(fine_tune.at("skill").get<int>(), fine_tune.at("skills").get<int>());
    Rng init = Rng::stream(0, {0}, Purpose::initialization);  // overwritten by the checkpoint
    Learner learner(settings.learner_config(where, !fine_tune.is_null()), init, rl::ExtrinsicReward{},
                    eval::FixedSkill{skill});
    if (app_->count("--steps") > 0 && steps_ <= 0)
      throw Error::invalid("roel sac", "steps", steps_, "a positive number of environment steps");
    const int steps =
        app_->count("--steps") > 0 ? static_cast<int>((steps_ + settings.train_freq - 1) / settings.train_freq) : 0;
    return Run::resume(dir, std::move(learner), steps);
  }

  /// curve.csv (one row per learning-curve point) and curve.png (mean ± SD of the evaluation
  /// return against environment steps, and the training episodes' mean return).
  static void write_curve(const std::filesystem::path& dir, const std::vector<nlohmann::json>& lines,
                          const std::string& label) {
    std::ostringstream csv;
    csv << "environment_steps,mean_return,sd_return,episodes,training_episode_return,alpha\n";
    for (const auto& line : lines) {
      if (!line.contains("evaluation")) continue;
      const auto& e = line.at("evaluation");
      csv << line.at("environment_steps").get<std::int64_t>() << ',' << e.at("mean_return").get<double>() << ','
          << e.at("sd_return").get<double>() << ',' << e.at("episodes").get<int>() << ',';
      if (line.contains("episode_return")) csv << line.at("episode_return").get<double>();
      csv << ',';
      if (line.contains("alpha")) csv << line.at("alpha").get<double>();
      csv << '\n';
    }
    io::write_file_atomically(dir / "curve.csv", csv.str());
    std::ostringstream gp;
    gp << "# " << label << " learning curve: written by `roel sac`, data in curve.csv\n"
       << "set terminal pngcairo size 900,500 font 'Sans,10'\n"
       << "set output 'curve.png'\n"
       << "set datafile separator ','\n"
       << "set key top left\n"
       << "set grid\n"
       << "set xlabel 'environment steps'\n"
       << "set ylabel 'episode return'\n"
       << "set title " << gp_quoted(label + " on BipedalWalker") << "\n"
       << "plot 'curve.csv' skip 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb '#c6dbef' title 'evaluation ± SD', \\\n"
       << "     '' skip 1 using 1:2 with lines lw 2 lc rgb '#08519c' title 'evaluation mean', \\\n"
       << "     '' skip 1 using 1:5 with lines lc rgb '#969696' title 'training episodes', \\\n"
       << "     300 with lines dt 2 lc rgb '#e6550d' title 'return 300'\n";
    draw_with_gnuplot(dir / "curve.gp", gp.str());
  }

  CLI::App* app_ = nullptr;
};

}  // namespace roel::cli
