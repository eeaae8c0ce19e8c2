#pragma once
/// The paper's quantitative evaluation (§5.2) of a trained DADS/ROEL agent on one terrain
/// encoding: figure 3's fitted normal per skill of the extrinsic return, and figure 4's skill-
/// dynamics prediction error per step on the hull's x-velocity, y-velocity and angle, for a few
/// randomly chosen skills.
///
/// Every episode's terrain seed and reset stream derive from (seed, encoding index, skill,
/// episode) only, so two agents evaluated with the same seed meet the same terrains, and the
/// result does not depend on the executor or its thread count.
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/envs/bipedal_walker.hpp"
#include "roel/eval/dynamics_error.hpp"
#include "roel/eval/skill_returns.hpp"
#include "roel/eval/skill_rollouts.hpp"

namespace roel::eval {

struct PaperEvaluationOptions {
  int episodes = 100;                ///< episodes per skill (paper: 100)
  int dynamics_skills = 5;           ///< skills whose dynamics error is measured (paper: 5 random)
  int max_steps = 0;                 ///< cut episodes at this many steps (0: the walker's 2000)
  std::uint64_t seed = 0;            ///< terrains, resets and the choice of dynamics skills
  std::uint64_t encoding_index = 0;  ///< which terrain of the evaluation (a stream id)
  /// Observation entries of figure 4: [2] hull x-velocity, [3] y-velocity, [0] angle.
  std::vector<int> dimensions{2, 3, 0};

  void validate() const {
    if (episodes <= 0) throw Error::invalid("evaluation", "episodes", episodes, "a positive count");
    if (dynamics_skills < 0) throw Error::invalid("evaluation", "dynamics_skills", dynamics_skills, "0 or more");
    if (max_steps < 0) throw Error::invalid("evaluation", "max_steps", max_steps, "0 (no cut) or more");
  }
};

struct PaperEvaluation {
  envs::TerrainEncoding encoding;
  std::vector<NormalFit> skill_returns;        ///< per skill k (figure 3)
  std::vector<std::vector<double>> returns;    ///< per skill, per episode
  std::vector<double> mean_episode_length;     ///< per skill
  std::vector<double> mean_displacement;       ///< per skill: mean hull x travelled (m)
  std::vector<double> reached_first_obstacle;  ///< per skill: fraction of episodes that got to it
  std::vector<int> dynamics_skills;            ///< the skills of figure 4
  DynamicsErrorCurve dynamics_error;           ///< mean ± SD over those skills (figure 4)

  /// The name of observation entry `dimension` in figure 4 and the summaries.
  static std::string entry_name(int dimension) {
    switch (dimension) {
      case 0: return "angle";
      case 2: return "x_velocity";
      case 3: return "y_velocity";
      default: return "observation_" + std::to_string(dimension);
    }
  }

  /// What the evaluation found, in the numbers `roel eval`'s summary.json reports per terrain:
  /// figure 3's dispersion, figure 4's mean error per entry, and what the skills do — how far
  /// they go (hull x, m) and whether they meet the terrain.
  nlohmann::json summary() const {
    nlohmann::json s{{"dispersion_of_skill_means", dispersion_of_means(skill_returns)},
                     {"dynamics_skills", dynamics_skills}};
    for (std::size_t d = 0; d < dynamics_error.dimensions.size(); ++d)
      s["dynamics_error_" + entry_name(dynamics_error.dimensions[d])] = dynamics_error.overall(d);
    s["mean_episode_length"] = std::accumulate(mean_episode_length.begin(), mean_episode_length.end(), 0.0) /
                               static_cast<double>(mean_episode_length.size());
    s["mean_displacement"] = mean_displacement;
    s["skills_travelling_over_5m"] =
        std::count_if(mean_displacement.begin(), mean_displacement.end(), [](double d) { return d > 5.0; });
    s["skills_reaching_first_obstacle"] =
        std::count_if(reached_first_obstacle.begin(), reached_first_obstacle.end(), [](double f) { return f >= 0.5; });
    return s;
  }
};

/// The skills of figure 4: `count` distinct skills drawn from the evaluation's own stream.
inline std::vector<int> choose_dynamics_skills(int skill_count, int count, std::uint64_t seed) {
  std::vector<int> all(static_cast<std::size_t>(skill_count));
  std::iota(all.begin(), all.end(), 0);
  Rng rng = Rng::stream(seed, {0xf14u}, Purpose::evaluation);
  for (int i = skill_count - 1; i > 0; --i) std::swap(all[i], all[rng.integer(0, i)]);
  all.resize(static_cast<std::size_t>(std::min(count, skill_count)));
  std::sort(all.begin(), all.end());
  return all;
}

/// `episodes` episodes of one-hot skill k of `sac` on `encoding`, in lockstep. Terrain seeds and
/// the reset stream derive from (seed, stream, k) only, so every agent evaluated with the same
/// seed and stream meets the same terrains (the paper's evaluation, `roel select`).
template <class Policy>
SkillEpisodes skill_episodes_on(const Policy& sac, int k, int skill_count, const envs::TerrainEncoding& encoding,
                                int episodes, std::uint64_t seed, std::uint64_t stream, bool keep_observations = false,
                                int max_steps = 0) {
  const auto id = static_cast<std::uint64_t>(k);
  Rng rng = Rng::stream(seed, {stream, id}, Purpose::evaluation);
  Rng terrain = Rng::stream(seed, {stream, id}, Purpose::terrain);
  std::vector<std::uint64_t> seeds(static_cast<std::size_t>(std::max(episodes, 0)));
  for (auto& s : seeds) s = terrain.next();
  return rollout_skill(
      sac, one_hot_skill(k, skill_count), episodes, [&](int e) { return envs::BipedalWalker(encoding, seeds[e]); }, rng,
      keep_observations, max_steps);
}

/// Evaluates `agent` (a DadsLearner: `agent.sac()`, `agent.skill_dynamics()`, a discrete prior
/// of `skill_count` skills) on `encoding`, skills in parallel on `executor`.
template <class Agent, class Exec>
PaperEvaluation evaluate_like_the_paper(const Agent& agent, int skill_count, const envs::TerrainEncoding& encoding,
                                        const PaperEvaluationOptions& options, Exec& executor) {
  options.validate();
  encoding.validate();
  PaperEvaluation out;
  out.encoding = encoding;
  out.dynamics_skills = choose_dynamics_skills(skill_count, options.dynamics_skills, options.seed);
  struct SkillResult {
    SkillEpisodes episodes;
    std::vector<std::vector<double>> error;
    std::vector<int> episodes_at_step;
  };
  const auto results = executor.map(static_cast<std::size_t>(skill_count), [&](std::size_t k) {
    const Vector z = one_hot_skill(static_cast<int>(k), skill_count);
    const bool measured = std::find(out.dynamics_skills.begin(), out.dynamics_skills.end(), static_cast<int>(k)) !=
                          out.dynamics_skills.end();
    SkillResult r;
    r.episodes = skill_episodes_on(agent.agent().sac(), static_cast<int>(k), skill_count, encoding, options.episodes,
                                   options.seed, options.encoding_index, measured, options.max_steps);
    if (measured)
      r.error = skill_prediction_error(agent.skill_dynamics(), z, r.episodes, options.dimensions, &r.episodes_at_step);
    return r;
  });
  std::vector<std::vector<std::vector<double>>> errors;
  std::vector<std::vector<int>> counts;
  for (int k = 0; k < skill_count; ++k) {
    const auto& r = results[k];
    out.returns.push_back(r.episodes.returns);
    out.skill_returns.push_back(fit_normal(r.episodes.returns));
    double length = 0.0;
    for (int l : r.episodes.lengths) length += l;
    out.mean_episode_length.push_back(length / static_cast<double>(r.episodes.lengths.size()));
    const auto& d = r.episodes.displacements;
    out.mean_displacement.push_back(std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(d.size()));
    const auto& reached = r.episodes.reached_first_obstacle;
    out.reached_first_obstacle.push_back(static_cast<double>(std::count(reached.begin(), reached.end(), true)) /
                                         static_cast<double>(reached.size()));
    if (!r.error.empty()) {
      errors.push_back(r.error);
      counts.push_back(r.episodes_at_step);
    }
  }
  out.dynamics_error = combine_skill_errors(errors, counts, options.dimensions);
  return out;
}

}  // namespace roel::eval
