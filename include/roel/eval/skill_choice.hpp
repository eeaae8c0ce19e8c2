#pragma once
/// Using a trained agent's skills on the walker (`roel select`, `roel plan`, Python): choose a
/// skill by the extrinsic return of a target terrain or by a demonstration, then fine-tune it
/// with SAC on the extrinsic reward of one terrain of that encoding. Every draw derives from
/// (seed, purpose) only — the same terrains for every skill and every agent of one seed, the
/// same result whatever the executor's thread count.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <numeric>
#include <vector>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/envs/bipedal_walker.hpp"
#include "roel/envs/terrain_encoding.hpp"
#include "roel/eval/paper_evaluation.hpp"
#include "roel/eval/skill_rollouts.hpp"
#include "roel/eval/skill_selection.hpp"
#include "roel/rl/sac_learner.hpp"

namespace roel::eval {

/// A chosen skill and the per-skill scores that chose it (the largest wins; the first among equals).
struct SkillChoice {
  int skill = 0;
  std::vector<double> scores;
};

/// Mean extrinsic return of one-hot skill k of `sac` over `episodes` episodes on `encoding`;
/// `stream` 0 is the selection's terrains, 1 the chosen skill's report (skill_episodes_on).
template <class Policy>
double mean_skill_return(const Policy& sac, int k, int skill_count, const envs::TerrainEncoding& encoding, int episodes,
                         std::uint64_t seed, std::uint64_t stream) {
  const auto e = skill_episodes_on(sac, k, skill_count, encoding, episodes, seed, stream);
  return std::accumulate(e.returns.begin(), e.returns.end(), 0.0) / static_cast<double>(e.returns.size());
}

/// The skill with the best mean extrinsic return on `encoding` (task "extrinsic"); skills in
/// parallel on `executor`, each on the same terrains.
template <class Policy, class Exec>
SkillChoice skill_with_best_return(const Policy& sac, int skill_count, const envs::TerrainEncoding& encoding,
                                   int episodes, std::uint64_t seed, Exec& executor) {
  if (episodes <= 0) throw Error::invalid("skill_with_best_return", "episodes", episodes, "a positive count");
  SkillChoice c;
  c.scores = executor.map(static_cast<std::size_t>(skill_count), [&](std::size_t k) {
    return mean_skill_return(sac, static_cast<int>(k), skill_count, encoding, episodes, seed, 0);
  });
  c.skill = best_index(c.scores);
  return c;
}

/// The skill under which the skill dynamics finds a demonstration (observation_dim × (T + 1))
/// most likely; the scores are log q(demonstration | z).
template <class Dynamics>
SkillChoice skill_explaining(const Dynamics& dynamics, int skill_count, const Eigen::Ref<const Matrix>& observations) {
  SkillChoice c;
  c.scores = demonstration_log_likelihoods(dynamics, skill_count, observations);
  c.skill = best_index(c.scores);
  return c;
}

/// The fine-tuning's loop: the skill's own (`skill_loop`, a DadsLearner's `config().agent`:
/// collection, updates, replay, SAC settings), evaluated over `episodes` episodes.
inline rl::SacLearnerConfig fine_tuning_config(rl::SacLearnerConfig skill_loop, int episodes) {
  skill_loop.replay_capacity = std::max(skill_loop.replay_capacity, skill_loop.sac.batch_size);
  skill_loop.evaluation_episodes = episodes;
  return skill_loop;
}

/// A skill fine-tuned with SAC on the extrinsic reward of one terrain, with its return on that
/// terrain before and after (the same evaluation episodes).
struct FineTunedSkill {
  using Learner = rl::SacLearner<envs::BipedalWalker, rl::ExtrinsicReward, FixedSkill>;
  Learner learner;
  double return_before = 0.0;
  double return_after = 0.0;
};

/// Fine-tunes skill k of `source` (the skill-conditioned SAC of a DadsLearner) for `steps`
/// training steps of `config` on one terrain of `encoding` drawn from `seed`, then evaluates it
/// and the untouched skill over `episodes` episodes of the same stream. `on_step(step, report)`
/// sees each training step (progress lines).
template <class SourceSac>
FineTunedSkill fine_tune_skill(const SourceSac& source, int k, int skill_count, const rl::SacLearnerConfig& config,
                               const envs::TerrainEncoding& encoding, int steps, int episodes, std::uint64_t seed,
                               const std::function<void(int, const rl::TrainStepReport&)>& on_step = {}) {
  if (steps <= 0) throw Error::invalid("fine_tune_skill", "steps", steps, "a positive number of training steps");
  if (episodes <= 0) throw Error::invalid("fine_tune_skill", "episodes", episodes, "a positive count");
  const Vector z = one_hot_skill(k, skill_count);
  Rng init = Rng::stream(seed, {2}, Purpose::initialization);
  FineTunedSkill out{fine_tuning_learner<envs::BipedalWalker>(source, z, config, init)};
  envs::BipedalWalker env(encoding, Rng::stream(seed, {2}, Purpose::terrain).next());
  Rng rng = Rng::stream(seed, {2}, Purpose::training);
  for (int s = 1; s <= steps; ++s) {
    const auto report = out.learner.train_step(env, rng);
    if (on_step) on_step(s, report);
  }
  Rng after_rng = Rng::stream(seed, {3}, Purpose::evaluation);
  out.return_after = out.learner.evaluate(env, episodes, after_rng);
  // The untouched skill as a learner of the same config, so both evaluations act alike.
  Rng before_init = Rng::stream(seed, {2}, Purpose::initialization);
  auto untouched = fine_tuning_learner<envs::BipedalWalker>(source, z, config, before_init);
  Rng before_rng = Rng::stream(seed, {3}, Purpose::evaluation);
  out.return_before = untouched.evaluate(env, episodes, before_rng);
  return out;
}

}  // namespace roel::eval
