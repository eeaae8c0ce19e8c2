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

/// The DADS learner of ROEL's inner loop and of the DADS baselines (paper appendix A.1).
struct DadsSettings {
  int skills = 20;                         ///< D one-hot skills, uniform prior
  std::vector<int> hidden{512, 512};       ///< actor, critics and skill dynamics
  int collect_steps = 500;                 ///< environment steps per DADS step
  int gradient_steps = 64;                 ///< SAC updates per DADS step
  int dynamics_steps = 8;                  ///< skill-dynamics Adam steps per DADS step
  int batch_size = 256;
  double learning_rate = 3e-4;             ///< actor, critics and dynamics
  double alpha = 0.1;                      ///< fixed entropy temperature
  int replay_capacity = 10000;
  int evaluation_episodes = 5;             ///< episodes of a POET score
  std::string variance = "fixed";          ///< skill-dynamics σ: "fixed" (unit, reference) or "learned"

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
    f("alpha", &DadsSettings::alpha, "SAC entropy temperature, fixed (paper: 0.1)");
    f("replay_capacity", &DadsSettings::replay_capacity, "replay buffer transitions (reference: 10000)");
    f("evaluation_episodes", &DadsSettings::evaluation_episodes, "episodes per POET score (paper: 5)");
    f("variance", &DadsSettings::variance, "skill-dynamics variance: fixed (reference) or learned");
  }

  void add_options(CLI::App& app) {
    for_each_setting([&](const char* key, auto member, const char* help) {
      app.add_option(std::string("--dads.") + key, this->*member, help)->capture_default_str();
    });
  }

  /// The learner configuration these settings describe; throws roel::Error naming the key.
  dads::DadsLearnerConfig learner_config(const std::string& where = "dads settings") const {
    if (skills < 2) throw Error::invalid(where, "dads.skills", skills, "at least 2");
    if (variance != "fixed" && variance != "learned")
      throw Error::invalid(where, "dads.variance", variance, "'fixed' or 'learned'");
    if (dynamics_steps < 0) throw Error::invalid(where, "dads.dynamics_steps", dynamics_steps, "0 or more");
    dads::DadsLearnerConfig c;
    c.agent.collect_steps = collect_steps;
    c.agent.gradient_steps = gradient_steps;
    c.agent.replay_capacity = replay_capacity;
    c.agent.evaluation_episodes = evaluation_episodes;
    c.agent.sac.actor_hidden = hidden;
    c.agent.sac.critic_hidden = hidden;
    c.agent.sac.batch_size = batch_size;
    c.agent.sac.actor_learning_rate = c.agent.sac.critic_learning_rate = learning_rate;
    c.agent.sac.alpha = alpha;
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

  nlohmann::json to_json() const {
    nlohmann::json j = nlohmann::json::object();
    for_each_setting([&](const char* key, auto member, const char*) { j[key] = this->*member; });
    return j;
  }
  static DadsSettings from_json(const nlohmann::json& j, const std::string& where) {
    DadsSettings s;
    if (!j.is_object()) throw Error(where + ": 'dads' is not an object");
    const nlohmann::json known = s.to_json();
    for (auto it = j.begin(); it != j.end(); ++it)
      if (!known.contains(it.key())) throw Error::invalid(where, "dads." + it.key(), it.value().dump(), "a DADS setting");
    try {
      for_each_setting([&](const char* key, auto member, const char*) { s.*member = j.value(key, s.*member); });
    } catch (const nlohmann::json::exception& e) {
      throw Error(where + ": a DADS setting has the wrong type: " + e.what());
    }
    s.learner_config(where);
    return s;
  }
};

/// POET's settings as options `--poet.<field>` (the fields of roel::PoetConfig).
inline void add_poet_options(CLI::App& app, PoetConfig& c) {
  PoetConfig::for_each_setting([&](const char* key, auto member, const char* help) {
    if (std::string_view(key) == "seed") return;  // --seed, at the top level of each subcommand
    app.add_option(std::string("--poet.") + key, c.*member, help)->capture_default_str();
  });
}

}  // namespace roel::cli
