#pragma once
/// Episodes of skills, run in lockstep — what the paper's evaluations (§5.2) are made of, and
/// what planning over skills (eval/skill_planning.hpp) executes.
///
/// The skill-conditioned policy acts deterministically (a = tanh μ(s, z)); all episodes step
/// together, so each step is one batched policy forward over the episodes still running
/// (features × episodes), not one small product per episode. Which skill an episode acts with
/// is a schedule's choice at every step: one skill throughout (`rollout_skill`), or a planner's.
#include <algorithm>
#include <concepts>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/nn/mlp.hpp"
#include "roel/rl/episodes.hpp"

namespace roel::eval {

/// What a skill's episodes did.
struct SkillEpisodes {
  std::vector<double> returns;       ///< extrinsic (environment) return of each episode
  std::vector<int> lengths;          ///< steps of each episode
  std::vector<Matrix> observations;  ///< per episode observation_dim × (length + 1), if kept
  /// For an environment with a `course_position()` (the walker's hull x): how far each episode
  /// went (last − first position), and whether it got to `first_obstacle_position()` (max
  /// position ≥ it). Empty for other environments.
  std::vector<double> displacements;
  std::vector<bool> reached_first_obstacle;
};

/// `episodes` episodes of the deterministic policy of `sac`, the skill of episode e at step t
/// chosen by `schedule(e, t, observation, skill)` (it writes `skill`, sized skill_dim). Episode
/// e runs on `make_env(e)` (a freshly built environment, e.g. a new terrain seed) reset from
/// its own stream of `rng`. `keep_observations` records every observation (for the dynamics
/// error). `max_steps` (> 0) cuts episodes shorter than the environment's own time limit.
template <class Policy, class MakeEnv, class Schedule>
SkillEpisodes rollout_skills(const Policy& sac, int episodes, MakeEnv&& make_env, Rng& rng, Schedule&& schedule,
                             bool keep_observations = false, int max_steps = 0) {
  using Env = std::decay_t<decltype(make_env(0))>;
  static_assert(Environment<Env>, "make_env must build an Environment");
  static_assert(std::invocable<Schedule&, int, int, ConstVectorRef, Eigen::Ref<Vector>>,
                "schedule(episode, step, observation, skill) writes the skill to act with");
  if (episodes <= 0) throw Error::invalid("rollout_skills", "episodes", episodes, "a positive count");
  constexpr int obs_dim = Env::observation_dim;
  std::vector<Env> envs;
  envs.reserve(static_cast<std::size_t>(episodes));
  for (int e = 0; e < episodes; ++e) envs.push_back(make_env(e));
  std::vector<Env*> copies;
  for (auto& env : envs) copies.push_back(&env);

  // The rollouts' part of the episodes: episode e is copy e, reset from its own stream of
  // `rng` (drawn in episode order), its skill the schedule's at every step.
  struct Rollouts {
    const Policy& sac;
    std::vector<Env>& envs;
    Rng& rng;
    Schedule& schedule;
    bool keep_observations;
    SkillEpisodes out{};
    std::vector<std::vector<float>> trace{};
    std::vector<double> start{}, farthest{};
    nn::Mlp<float>::Workspace ws{};
    Matrix input{};

    void begin(int e, Env& env, Eigen::Ref<Vector>) {
      Rng episode_rng(rng.next());
      env.reset(episode_rng);
      if constexpr (CourseEnvironment<Env>) {
        start[e] = env.course_position();
        farthest[e] = start[e];
      }
      if (keep_observations) {
        const ConstVectorRef o = env.observation();
        trace[e].assign(o.data(), o.data() + obs_dim);
      }
    }
    void choose(int e, std::int64_t t, ConstVectorRef observation, Eigen::Ref<Vector> skill) {
      schedule(e, static_cast<int>(t), observation, skill);
    }
    void act(ConstMatrixRef observations, ConstMatrixRef skills, Matrix& actions, std::span<const int>) {
      sac.act_deterministic(observations, skills, ws, input, actions);
    }
    void transition(const rl::CopyStep& step) {
      const auto e = static_cast<std::size_t>(step.copy);
      out.returns[e] += step.result.reward;
      ++out.lengths[e];
      // An episode's position changes only when it steps, so its farthest point is read here.
      if constexpr (CourseEnvironment<Env>) farthest[e] = std::max(farthest[e], envs[e].course_position());
      if (keep_observations)
        trace[e].insert(trace[e].end(), step.next_observation.data(), step.next_observation.data() + obs_dim);
    }
  } rollouts{sac, envs, rng, schedule, keep_observations};
  rollouts.out.returns.assign(static_cast<std::size_t>(episodes), 0.0);
  rollouts.out.lengths.assign(static_cast<std::size_t>(episodes), 0);
  rollouts.trace.resize(keep_observations ? static_cast<std::size_t>(episodes) : 0);
  rollouts.start.resize(static_cast<std::size_t>(episodes));
  rollouts.farthest.resize(static_cast<std::size_t>(episodes));
  rl::EpisodeBatch<Env> batch(std::move(copies), sac.skill_dim());
  rl::play_to_end(batch, rollouts, max_steps);
  SkillEpisodes out = std::move(rollouts.out);
  if constexpr (CourseEnvironment<Env>)
    for (int e = 0; e < episodes; ++e) {
      out.displacements.push_back(envs[e].course_position() - rollouts.start[e]);
      out.reached_first_obstacle.push_back(rollouts.farthest[e] >= envs[e].first_obstacle_position());
    }
  if (keep_observations)
    for (int e = 0; e < episodes; ++e)
      out.observations.push_back(Eigen::Map<const Matrix>(rollouts.trace[e].data(), obs_dim, out.lengths[e] + 1));
  return out;
}

/// `episodes` episodes with one skill `skill` throughout (see rollout_skills).
template <class Policy, class MakeEnv>
SkillEpisodes rollout_skill(const Policy& sac, ConstVectorRef skill, int episodes, MakeEnv&& make_env, Rng& rng,
                            bool keep_observations = false, int max_steps = 0) {
  if (skill.size() != sac.skill_dim())
    throw Error::invalid("rollout_skill", "skill width", skill.size(),
                         "the policy's skill_dim " + std::to_string(sac.skill_dim()));
  return rollout_skills(
      sac, episodes, std::forward<MakeEnv>(make_env), rng,
      [&skill](int, int, ConstVectorRef, Eigen::Ref<Vector> z) { z = skill; }, keep_observations, max_steps);
}

/// The one-hot skill vector e_k of a discrete prior with `count` skills.
inline Vector one_hot_skill(int k, int count) {
  if (k < 0 || k >= count)
    throw Error::invalid("skill", "skill", k, "an index in [0, " + std::to_string(count - 1) + "]");
  Vector z = Vector::Zero(count);
  z[k] = 1.0f;
  return z;
}

}  // namespace roel::eval
