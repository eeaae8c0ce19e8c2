#pragma once
/// PoetConfig — the parameters of the POET loop, with ROEL's values (paper appendix A.2) as the
/// defaults. Validated in one place; JSON and the command's options from its settings table.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/settings.hpp"

namespace roel::poet {

struct PoetConfig {
  static constexpr const char* settings_name = "POET";
  std::uint64_t seed = 0;                 ///< master seed: every random stream derives from it
  int iterations = 24;                    ///< outer-loop iterations (paper: 24)
  int capacity = 6;                       ///< active ea-pairs (paper: 6)
  int training_steps_per_iteration = 40;  ///< learner train_step calls per pair per iteration
  int reproduce_every = 3;                ///< reproduction every M iterations (iteration > 0)
  int transfer_every = 8;                 ///< transfer every T iterations
  int children_per_parent = 3;            ///< mutations tried per eligible parent
  int max_admitted = 3;                   ///< children admitted per reproduction step, at most
  double reproduction_threshold = -0.1;   ///< a parent's score must be ≥ this to reproduce
  double mc_lower = 0.05;                 ///< minimal criterion [lower, upper] on a child's score
  double mc_upper = 100.0;
  int novelty_k = 5;               ///< nearest neighbours in the novelty mean
  int transfer_window = 5;         ///< transfer threshold = best of the last N self-scores
  int max_mutation_attempts = 50;  ///< mutations per child before giving up on duplicates
  /// Which transfers may be adopted. "proposals" (Enhanced POET's reference,
  /// `update_dicts_after_transfer`): a direct transfer that beats the target's threshold only
  /// screens its source in for a fine-tuned proposal; the best proposal above the threshold is
  /// adopted. "direct_or_proposals" (roel 0.1): the best of direct and fine-tuned scores.
  std::string transfer_rule = "proposals";
  /// When the oldest pairs retire over capacity. "after_admissions" (the reference's
  /// `adjust_envs_niches`: every child of a step chooses its initial agent among all pairs,
  /// then the oldest retire); "on_admission" (roel 0.1: each admission retires at once).
  std::string retire_rule = "after_admissions";
  /// Also log the score matrix behind PATA-EC (every environment × every agent, archive
  /// included) in each reproduction line. Off by default: it grows with the square of the
  /// archive (24.7 of 25 MB of metrics.jsonl over a 300-iteration run; docs/reliability.md).
  bool log_pata_ec_scores = false;

  bool operator==(const PoetConfig&) const = default;

  /// The settings as a table: f(key, &PoetConfig::member, help) for each, in declaration order.
  /// JSON reading and writing and the command's --poet.* options all come from it, so a new
  /// setting is added here once.
  template <class F>
  static void for_each_setting(F&& f) {
    f("seed", &PoetConfig::seed, "master seed");
    f("iterations", &PoetConfig::iterations, "POET iterations (paper: 24)");
    f("capacity", &PoetConfig::capacity, "active ea-pairs at most (paper: 6)");
    f("training_steps_per_iteration", &PoetConfig::training_steps_per_iteration,
      "learner training steps per pair per iteration (paper: 40)");
    f("reproduce_every", &PoetConfig::reproduce_every, "iterations between reproductions (paper: 3)");
    f("transfer_every", &PoetConfig::transfer_every, "iterations between transfers (paper: 8)");
    f("children_per_parent", &PoetConfig::children_per_parent, "mutations tried per parent (paper: 3)");
    f("max_admitted", &PoetConfig::max_admitted, "children admitted per reproduction (paper: 3)");
    f("reproduction_threshold", &PoetConfig::reproduction_threshold, "score a parent needs to reproduce (paper: -0.1)");
    f("mc_lower", &PoetConfig::mc_lower, "minimal criterion, lower bound (paper: 0.05)");
    f("mc_upper", &PoetConfig::mc_upper, "minimal criterion, upper bound (paper: 100)");
    f("novelty_k", &PoetConfig::novelty_k, "nearest neighbours of the novelty score (paper: 5)");
    f("transfer_window", &PoetConfig::transfer_window, "self-scores the transfer threshold looks back on");
    f("max_mutation_attempts", &PoetConfig::max_mutation_attempts, "mutations per child before giving up");
    f("transfer_rule", &PoetConfig::transfer_rule,
      "proposals (Enhanced POET: only fine-tuned proposals are adopted) or direct_or_proposals (roel 0.1)");
    f("retire_rule", &PoetConfig::retire_rule,
      "after_admissions (reference: oldest pairs retire after a reproduction step) or on_admission (roel 0.1)");
    f("log_pata_ec_scores", &PoetConfig::log_pata_ec_scores,
      "log the whole PATA-EC score matrix in each reproduction line (grows with the archive squared)");
  }

  /// Original POET's values for the ES learner on extrinsic return (poet.md), for comparison.
  static PoetConfig original_poet() {
    PoetConfig c;
    c.reproduction_threshold = 200.0;
    c.mc_lower = 25.0;
    c.mc_upper = 340.0;
    c.max_admitted = 1;
    c.training_steps_per_iteration = 1;
    c.capacity = 20;
    c.reproduce_every = 150;
    c.transfer_every = 25;
    c.iterations = 2000;
    return c;
  }

  void validate(const std::string& where = "PoetConfig") const {
    auto positive = [&](const char* key, int value) {
      if (value <= 0) throw Error::invalid(where, key, value, "a positive integer");
    };
    positive("iterations", iterations);
    positive("capacity", capacity);
    positive("training_steps_per_iteration", training_steps_per_iteration);
    positive("reproduce_every", reproduce_every);
    positive("transfer_every", transfer_every);
    positive("children_per_parent", children_per_parent);
    positive("max_admitted", max_admitted);
    positive("novelty_k", novelty_k);
    positive("transfer_window", transfer_window);
    positive("max_mutation_attempts", max_mutation_attempts);
    if (transfer_rule != "proposals" && transfer_rule != "direct_or_proposals")
      throw Error::invalid(where, "transfer_rule", transfer_rule, "'proposals' or 'direct_or_proposals'");
    if (retire_rule != "after_admissions" && retire_rule != "on_admission")
      throw Error::invalid(where, "retire_rule", retire_rule, "'after_admissions' or 'on_admission'");
    if (!std::isfinite(reproduction_threshold))
      throw Error::invalid(where, "reproduction_threshold", reproduction_threshold, "a finite number");
    if (!std::isfinite(mc_lower)) throw Error::invalid(where, "mc_lower", mc_lower, "a finite number");
    if (!std::isfinite(mc_upper) || mc_upper < mc_lower)
      throw Error::invalid(where, "mc_upper", mc_upper,
                           "a finite number ≥ mc_lower (" + std::to_string(mc_lower) + ")");
  }

  nlohmann::json to_json() const { return settings_to_json(*this); }
  /// Reads every key present (absent keys keep their defaults); unknown keys and wrong types
  /// are errors naming the key.
  static PoetConfig from_json(const nlohmann::json& j, const std::string& where = "PoetConfig") {
    return settings_from_json<PoetConfig>(j, where);
  }
};

}  // namespace roel::poet
