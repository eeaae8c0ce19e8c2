#pragma once
// The `roel` command's settings: one aggregate per area, bound to CLI11 options (and so to
// TOML keys through TomlConfig), stored in a run's config.json, and read back from it by
// the commands that load a trained run (eval, render, select). Ranges are checked by the
// library's own validate() functions, so there is one place per rule.
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/core/error.hpp>
#include <roel/core/rng.hpp>
#include <roel/core/settings.hpp>
#include <roel/dads/learner.hpp>
#include <roel/envs/bipedal_walker.hpp>
#include <roel/poet/config.hpp>

namespace roel::cli {

/// The `--<prefix>.<key>` options of a settings table (core/settings.hpp gives its JSON), so
/// TOML keys `[<prefix>] <key> = …` too.
template <SettingsTable S>
void add_setting_options(CLI::App& app, S& settings, const std::string& prefix) {
  S::for_each_setting([&](const char* key, auto member, const char* help) {
    app.add_option("--" + prefix + "." + key, settings.*member, help)->capture_default_str();
  });
}

/// The library's DADS learner defaults (the paper's appendix A.1 as the reference runs them):
/// DadsSettings reads every default it has from here instead of declaring it again.
inline const dads::DadsLearnerConfig& library_dads_defaults() {
  static const dads::DadsLearnerConfig defaults;
  return defaults;
}

/// The DADS learner of ROEL's inner loop and of the DADS baselines (paper appendix A.1), as flat
/// settings: one value where the learner has several fields (`hidden` sets the actor, critics and
/// skill dynamics; `learning_rate` their three Adam rates).
struct DadsSettings {
  int skills = 20;  ///< D one-hot skills, uniform prior (paper: 20; the prior's size, not a learner field)
  std::vector<int> hidden = library_dads_defaults().agent.sac.actor_hidden;  ///< actor, critics, skill dynamics
  int collect_steps = library_dads_defaults().agent.collect_steps;         ///< environment steps per DADS step
  int gradient_steps = library_dads_defaults().agent.gradient_steps;       ///< SAC updates per DADS step
  int dynamics_steps = library_dads_defaults().dynamics.steps_per_iteration;  ///< skill-dynamics Adam steps per DADS step
  int batch_size = library_dads_defaults().agent.sac.batch_size;
  double learning_rate = library_dads_defaults().agent.sac.actor_learning_rate;  ///< actor, critics and dynamics
  double alpha = library_dads_defaults().agent.sac.alpha;  ///< entropy temperature: initial value when learned
  bool learn_alpha = library_dads_defaults().agent.sac.learn_alpha;  ///< tune α towards target_entropy (reference)
  /// −|A|/2, TF-Agents 0.4's default (DADS pins it): what DadsLearner fills in for an unset one.
  double target_entropy = -0.5 * BipedalWalker::action_dim;
  double reward_scale = library_dads_defaults().agent.sac.reward_scale;  ///< 1/agent_entropy (reference: 10)
  int replay_capacity = library_dads_defaults().agent.replay_capacity;
  int initial_collect_steps = library_dads_defaults().initial_collect_steps;  ///< untrained-policy steps first
  int evaluation_episodes = library_dads_defaults().agent.evaluation_episodes;  ///< episodes of a POET score
  /// POET score: intrinsic reward per step ("step_mean"), or "episode_return".
  std::string score = library_dads_defaults().score == dads::DadsLearnerConfig::Score::step_mean ? "step_mean"
                                                                                                 : "episode_return";
  /// Skill-dynamics σ: "fixed" (unit, reference) or "learned".
  std::string variance = library_dads_defaults().dynamics.variance == nn::MixtureVariance::fixed_unit ? "fixed" : "learned";
  bool reward_once_per_step = library_dads_defaults().reward_once_per_step;  ///< score the buffer once per DADS step
  /// The networks' products: "fp32" (paper) or "bf16" (fp32 accumulation; nn/gemm.hpp).
  std::string precision = nn::to_string(library_dads_defaults().agent.sac.precision);

  /// The settings as a table: f(key, &DadsSettings::member, help). The --dads.* options and the
  /// JSON of config.json both come from it.
  template <class F>
  static void for_each_setting(F&& f) {
    f("skills", &DadsSettings::skills, "number of one-hot skills (paper: 20)");
    f("hidden", &DadsSettings::hidden, "hidden widths of actor, critics, skill dynamics (paper: 512 512)");
    f("collect_steps", &DadsSettings::collect_steps, "environment steps per DADS step (paper: 500)");
    f("gradient_steps", &DadsSettings::gradient_steps, "SAC updates per DADS step (paper: 64)");
    f("dynamics_steps", &DadsSettings::dynamics_steps, "skill-dynamics steps per DADS step (reference: 8)");
    f("batch_size", &DadsSettings::batch_size, "minibatch size (paper: 256)");
    f("learning_rate", &DadsSettings::learning_rate, "Adam learning rate (paper: 3e-4)");
    f("alpha", &DadsSettings::alpha, "SAC entropy temperature, its initial value when learned (reference: 1)");
    f("learn_alpha", &DadsSettings::learn_alpha,
      "learn α towards target_entropy (reference) or keep it fixed (with alpha 0.1, reward_scale 1: the paper's words)");
    f("target_entropy", &DadsSettings::target_entropy, "target entropy of learned α (reference: -|A|/2 = -2)");
    f("reward_scale", &DadsSettings::reward_scale, "intrinsic reward scale in the TD target (reference: 1/0.1 = 10)");
    f("replay_capacity", &DadsSettings::replay_capacity, "replay buffer transitions (reference: 10000)");
    f("initial_collect_steps", &DadsSettings::initial_collect_steps,
      "environment steps collected before the first DADS step (reference: 2000)");
    f("evaluation_episodes", &DadsSettings::evaluation_episodes, "episodes per POET score (paper: 5)");
    f("score", &DadsSettings::score, "POET score: step_mean (intrinsic reward per step, paper) or episode_return");
    f("variance", &DadsSettings::variance, "skill-dynamics variance: fixed (reference) or learned");
    f("reward_once_per_step", &DadsSettings::reward_once_per_step,
      "score the replay buffer once per DADS step rather than every batch (bit-identical rewards)");
    f("precision", &DadsSettings::precision,
      "the networks' products (actor, critics, skill dynamics, eq. 3): fp32 (paper) or bf16 with fp32 "
      "accumulation (CPUs with AVX512_BF16)");
  }

  void add_options(CLI::App& app) { add_setting_options(app, *this, "dads"); }
  void validate(const std::string& where) const { learner_config(where); }

  /// The learner configuration these settings describe; throws roel::Error naming the key.
  dads::DadsLearnerConfig learner_config(const std::string& where = "dads settings") const {
    if (skills < 2) throw Error::invalid(where, "dads.skills", skills, "at least 2");
    if (variance != "fixed" && variance != "learned")
      throw Error::invalid(where, "dads.variance", variance, "'fixed' or 'learned'");
    if (dynamics_steps < 0) throw Error::invalid(where, "dads.dynamics_steps", dynamics_steps, "0 or more");
    if (score != "episode_return" && score != "step_mean")
      throw Error::invalid(where, "dads.score", score, "'episode_return' or 'step_mean'");
    dads::DadsLearnerConfig c;
    c.agent.sac.precision = c.dynamics.precision = nn::parse_precision(precision, where, "dads.precision");
    c.agent.collect_steps = collect_steps;
    c.agent.gradient_steps = gradient_steps;
    c.agent.replay_capacity = replay_capacity;
    c.agent.evaluation_episodes = evaluation_episodes;
    c.agent.sac.actor_hidden = hidden;
    c.agent.sac.critic_hidden = hidden;
    c.agent.sac.batch_size = batch_size;
    c.agent.sac.actor_learning_rate = c.agent.sac.critic_learning_rate = learning_rate;
    c.agent.sac.alpha = alpha;
    c.agent.sac.learn_alpha = learn_alpha;
    c.agent.sac.target_entropy = target_entropy;
    c.agent.sac.reward_scale = reward_scale;
    c.initial_collect_steps = initial_collect_steps;
    c.score = score == "step_mean" ? dads::DadsLearnerConfig::Score::step_mean : dads::DadsLearnerConfig::Score::episode_return;
    c.reward_once_per_step = reward_once_per_step;
    c.dynamics.hidden = hidden;
    c.dynamics.batch_size = batch_size;
    c.dynamics.learning_rate = learning_rate;
    c.dynamics.steps_per_iteration = dynamics_steps;
    c.dynamics.variance = variance == "learned" ? nn::MixtureVariance::learned : nn::MixtureVariance::fixed_unit;
    c.dynamics.observation_dim = BipedalWalker::observation_dim;
    c.dynamics.skill_dim = skills;
    try {
      c.validate();
      c.dynamics.validate();
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    }
    return c;
  }

  /// A freshly initialized learner for environments of type Env.
  template <class Env>
  dads::DadsLearner<Env> make_learner(std::uint64_t seed, const std::string& where = "dads settings") const {
    Rng init = Rng::stream(seed, {0}, Purpose::initialization);
    return dads::DadsLearner<Env>(learner_config(where), dads::DiscreteUniformPrior(skills), init);
  }

  nlohmann::json to_json() const { return settings_to_json(*this); }
  static DadsSettings from_json(const nlohmann::json& j, const std::string& where) {
    return settings_from_json<DadsSettings>(j, where, "dads");
  }
};

/// How ROEL's terrains mutate (roel::TerrainMutation) as options `--terrain.<field>`.
inline void add_terrain_options(CLI::App& app, TerrainMutation& m) { add_setting_options(app, m, "terrain"); }

/// POET's settings as options `--poet.<field>` (the fields of roel::PoetConfig).
inline void add_poet_options(CLI::App& app, PoetConfig& c) {
  PoetConfig::for_each_setting([&](const char* key, auto member, const char* help) {
    if (std::string_view(key) == "seed") return;  // --seed, at the top level of each subcommand
    app.add_option(std::string("--poet.") + key, c.*member, help)->capture_default_str();
  });
}

}  // namespace roel::cli
