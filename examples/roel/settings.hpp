#pragma once
// The `roel` command's settings: one aggregate per area, bound to CLI11 options (and so to
// TOML keys through io::TomlConfig), stored in a run's config.json, and read back from it by
// the commands that load a trained run (eval, render, select). Ranges are checked by the
// library's own validate() functions, so there is one place per rule.
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/core/error.hpp>
#include <roel/core/rng.hpp>
#include <roel/dads/learner.hpp>
#include <roel/envs/bipedal_walker.hpp>
#include <roel/poet/config.hpp>

namespace roel::cli {

/// A settings aggregate S declares its table once — `static void for_each_setting(f)` calling
/// f(key, &S::member, help) — and `void validate(const std::string& where) const`; these three
/// give it its `--<prefix>.<key>` options, its config.json object and its reading back.
template <class S>
void add_setting_options(CLI::App& app, S& settings, const std::string& prefix) {
  S::for_each_setting([&](const char* key, auto member, const char* help) {
    app.add_option("--" + prefix + "." + key, settings.*member, help)->capture_default_str();
  });
}
template <class S>
nlohmann::json settings_to_json(const S& settings) {
  nlohmann::json j = nlohmann::json::object();
  S::for_each_setting([&](const char* key, auto member, const char*) { j[key] = settings.*member; });
  return j;
}
/// Reads `j` (the object under `prefix` in a config.json) over the defaults: an unknown key or
/// a wrong type is an error naming it; then validates.
template <class S>
S settings_from_json(const nlohmann::json& j, const std::string& where, const std::string& prefix) {
  S s;
  if (!j.is_object()) throw Error(where + ": '" + prefix + "' is not an object");
  const nlohmann::json known = settings_to_json(s);
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!known.contains(it.key()))
      throw Error::invalid(where, prefix + "." + it.key(), it.value().dump(), "a " + prefix + " setting");
  std::string key;
  try {
    S::for_each_setting([&](const char* k, auto member, const char*) {
      key = k;
      s.*member = j.value(k, s.*member);
    });
  } catch (const nlohmann::json::exception& e) {
    throw Error::invalid(where, prefix + "." + key, j.at(key).dump(), "the type of its default (" + std::string(e.what()) + ")");
  }
  s.validate(where);
  return s;
}

/// The DADS learner of ROEL's inner loop and of the DADS baselines (paper appendix A.1).
struct DadsSettings {
  int skills = 20;                         ///< D one-hot skills, uniform prior
  std::vector<int> hidden{512, 512};       ///< actor, critics and skill dynamics
  int collect_steps = 500;                 ///< environment steps per DADS step
  int gradient_steps = 64;                 ///< SAC updates per DADS step
  int dynamics_steps = 8;                  ///< skill-dynamics Adam steps per DADS step
  int batch_size = 256;
  double learning_rate = 3e-4;             ///< actor, critics and dynamics
  double alpha = 1.0;                      ///< entropy temperature: initial value when learned
  bool learn_alpha = true;                 ///< tune α towards target_entropy (reference) or keep it fixed
  double target_entropy = -2.0;            ///< −|A|/2, TF-Agents 0.4's default (DADS pins it)
  double reward_scale = 10.0;              ///< 1/agent_entropy (reference: agent_entropy 0.1)
  int replay_capacity = 10000;
  int initial_collect_steps = 2000;        ///< untrained-policy steps before the first DADS step's
  int evaluation_episodes = 5;             ///< episodes of a POET score
  std::string score = "step_mean";         ///< POET score: intrinsic reward per step, or episode_return
  std::string variance = "fixed";          ///< skill-dynamics σ: "fixed" (unit, reference) or "learned"
  bool reward_once_per_step = true;        ///< score the buffer once per DADS step (same rewards, faster)
  std::string precision = "fp32";          ///< the networks' products: fp32 (paper) or bf16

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
inline void add_terrain_options(CLI::App& app, TerrainMutation& m) {
  app.add_option("--terrain.max_ground_roughness", m.max_ground_roughness,
                 "highest roughness a mutation reaches (POET: 10; the paper's ROEL saw at most 1)")
      ->capture_default_str();
  app.add_option("--terrain.max_pit_gap", m.max_pit_gap, "highest pit-gap bound a mutation reaches (POET: 8)")
      ->capture_default_str();
  app.add_option("--terrain.max_stump_height", m.max_stump_height, "highest stump-height bound (POET: 5)")
      ->capture_default_str();
  app.add_option("--terrain.stair", m.stair, "mutate stairs too (paper: not used in training)")->capture_default_str();
}

/// POET's settings as options `--poet.<field>` (the fields of roel::PoetConfig).
inline void add_poet_options(CLI::App& app, PoetConfig& c) {
  PoetConfig::for_each_setting([&](const char* key, auto member, const char* help) {
    if (std::string_view(key) == "seed") return;  // --seed, at the top level of each subcommand
    app.add_option(std::string("--poet.") + key, c.*member, help)->capture_default_str();
  });
}

}  // namespace roel::cli
