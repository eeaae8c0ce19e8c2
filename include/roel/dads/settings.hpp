#pragma once
/// DadsSettings — the DADS learner of ROEL's inner loop and of the DADS baselines (paper
/// appendix A.1) as one flat settings table (core/settings.hpp): one value where the learner has
/// several fields (`hidden` sets the actor, critics and skill dynamics; `learning_rate` their
/// three Adam rates). It is what a run's config.json stores under "dads", so a trained run can
/// rebuild its agent (run/trained_run.hpp); the roel command's `--dads.*` options and TOML keys
/// come from the same table. Every default is the library's DadsLearnerConfig default.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/settings.hpp"
#include "roel/dads/learner.hpp"
#include "roel/dads/skill_prior.hpp"

namespace roel::dads {

/// The library's DADS learner defaults: DadsSettings reads every default from here.
inline const DadsLearnerConfig& library_defaults() {
  static const DadsLearnerConfig defaults;
  return defaults;
}

struct DadsSettings {
  static constexpr const char* settings_name = "DADS";

  int skills = 20;  ///< D one-hot skills, uniform prior (paper: 20; the prior's size, not a learner field)
  std::vector<int> hidden = library_defaults().agent.sac.actor_hidden;   ///< actor, critics, skill dynamics
  int collect_steps = library_defaults().agent.collect_steps;            ///< environment steps per DADS step
  int gradient_steps = library_defaults().agent.gradient_steps;          ///< SAC updates per DADS step
  int dynamics_steps = library_defaults().dynamics.steps_per_iteration;  ///< skill-dynamics Adam steps per DADS step
  int batch_size = library_defaults().agent.sac.batch_size;
  double learning_rate = library_defaults().agent.sac.actor_learning_rate;  ///< actor, critics and dynamics
  double alpha = library_defaults().agent.sac.alpha;            ///< entropy temperature: initial value when learned
  bool learn_alpha = library_defaults().agent.sac.learn_alpha;  ///< tune α towards target_entropy (reference)
  /// Unset (null): DadsLearner's −|A|/2 for the environment it is made for (TF-Agents 0.4's
  /// default, which DADS pins; −2 on BipedalWalker).
  std::optional<double> target_entropy = library_defaults().agent.sac.target_entropy;
  double reward_scale = library_defaults().agent.sac.reward_scale;  ///< 1/agent_entropy (reference: 10)
  int replay_capacity = library_defaults().agent.replay_capacity;
  int initial_collect_steps = library_defaults().initial_collect_steps;    ///< untrained-policy steps first
  int evaluation_episodes = library_defaults().agent.evaluation_episodes;  ///< episodes of a POET score
  /// POET score: intrinsic reward per step ("step_mean"), or "episode_return".
  DadsLearnerConfig::Score score = library_defaults().score;
  /// Skill-dynamics σ: "fixed" (unit, reference) or "learned".
  nn::MixtureVariance variance = library_defaults().dynamics.variance;
  bool reward_once_per_step = library_defaults().reward_once_per_step;  ///< score the buffer once per DADS step
  /// The networks' products: "fp32" (paper) or "bf16" (fp32 accumulation; nn/gemm.hpp).
  nn::Precision precision = library_defaults().agent.sac.precision;
  /// The skill dynamics' and eq. 3's products when they differ from the actor's and critics'
  /// (unset, null: `precision`, as every config written before this key).
  std::optional<nn::Precision> dynamics_precision;

  /// The settings as a table: f(key, &DadsSettings::member, help).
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
    f("target_entropy", &DadsSettings::target_entropy,
      "target entropy of learned α (unset: -|A|/2, the reference's; -2 on BipedalWalker)");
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
    f("dynamics_precision", &DadsSettings::dynamics_precision,
      "the skill dynamics' and eq. 3's products alone: fp32 or bf16 (unset: as precision)");
  }

  void validate(const std::string& where) const { (void)learner_config(where); }

  /// The learner configuration these settings describe (the environment's dimensions are
  /// filled in by DadsLearner); throws roel::Error naming the key.
  DadsLearnerConfig learner_config(const std::string& where = "DADS settings") const {
    if (skills < 2) throw Error::invalid(where, "dads.skills", skills, "at least 2");
    if (dynamics_steps < 0) throw Error::invalid(where, "dads.dynamics_steps", dynamics_steps, "0 or more");
    DadsLearnerConfig c;
    c.agent.sac.precision = precision;
    c.dynamics.precision = dynamics_precision.value_or(precision);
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
    c.score = score;
    c.reward_once_per_step = reward_once_per_step;
    c.dynamics.hidden = hidden;
    c.dynamics.batch_size = batch_size;
    c.dynamics.learning_rate = learning_rate;
    c.dynamics.steps_per_iteration = dynamics_steps;
    c.dynamics.variance = variance;
    try {
      c.validate();
      // The environment's dimensions are checked when a learner is made for it.
      SkillDynamicsConfig probe = c.dynamics;
      probe.observation_dim = std::numeric_limits<int>::max();
      probe.skill_dim = skills;
      probe.validate();
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    }
    return c;
  }

  /// A freshly initialized learner for environments of type Env, from the run's `seed` (its
  /// initialization stream, as a run starts one).
  template <class Env>
  DadsLearner<Env> make_learner(std::uint64_t seed, const std::string& where = "DADS settings") const {
    DadsLearnerConfig config = learner_config(where);
    Rng init = Rng::stream(seed, {0}, Purpose::initialization);
    try {
      return DadsLearner<Env>(std::move(config), DiscreteUniformPrior(skills), init);
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    }
  }

  nlohmann::json to_json() const { return settings_to_json(*this); }
  static DadsSettings from_json(const nlohmann::json& j, const std::string& where) {
    return settings_from_json<DadsSettings>(j, where, "dads");
  }
  /// The settings a run stored under "dads" in its config.json (`where`: that file).
  static DadsSettings of_run_config(const nlohmann::json& config, const std::string& where) {
    if (!config.is_object() || !config.contains("dads"))
      throw Error(where +
                  ": no 'dads' learner settings (store DadsSettings::to_json() there to make the run loadable)");
    return from_json(config.at("dads"), where);
  }
};

}  // namespace roel::dads
