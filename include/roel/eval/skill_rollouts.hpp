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
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/nn/mlp.hpp"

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

/// An environment whose episodes travel along a course (BipedalWalker).
template <class E>
concept CourseEnvironment = requires(const E& e) {
  { e.course_position() } -> std::convertible_to<double>;
  { e.first_obstacle_position() } -> std::convertible_to<double>;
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
  SkillEpisodes out;
  out.returns.assign(static_cast<std::size_t>(episodes), 0.0);
  out.lengths.assign(static_cast<std::size_t>(episodes), 0);
  std::vector<std::vector<float>> trace(keep_observations ? episodes : 0);
  std::vector<double> start, farthest;
  for (int e = 0; e < episodes; ++e) {
    envs.push_back(make_env(e));
    Rng episode_rng(rng.next());
    envs.back().reset(episode_rng);
    if constexpr (CourseEnvironment<Env>) {
      start.push_back(envs.back().course_position());
      farthest.push_back(start.back());
    }
    if (keep_observations) {
      const ConstVectorRef o = envs.back().observation();
      trace[e].assign(o.data(), o.data() + obs_dim);
    }
  }
  std::vector<int> running(static_cast<std::size_t>(episodes));
  for (int e = 0; e < episodes; ++e) running[e] = e;
  Matrix observations(obs_dim, episodes), skills, input, actions;
  nn::Mlp<float>::Workspace ws;
  for (int t = 0; !running.empty() && (max_steps <= 0 || t < max_steps); ++t) {
    const auto n = static_cast<Eigen::Index>(running.size());
    observations.resize(obs_dim, n);
    skills.resize(sac.skill_dim(), n);
    for (Eigen::Index i = 0; i < n; ++i) {
      observations.col(i) = envs[running[i]].observation();
      schedule(running[i], t, ConstVectorRef(observations.col(i)), Eigen::Ref<Vector>(skills.col(i)));
    }
    sac.act_deterministic(observations, skills, ws, input, actions);
    std::vector<int> still;
    still.reserve(running.size());
    for (Eigen::Index i = 0; i < n; ++i) {
      const int e = running[i];
      const StepResult r = envs[e].step(actions.col(i));
      out.returns[e] += r.reward;
      ++out.lengths[e];
      if constexpr (CourseEnvironment<Env>) farthest[e] = std::max(farthest[e], envs[e].course_position());
      if (keep_observations) {
        const ConstVectorRef o = envs[e].observation();
        trace[e].insert(trace[e].end(), o.data(), o.data() + obs_dim);
      }
      if (!(r.terminated || r.truncated)) still.push_back(e);
    }
    running = std::move(still);
  }
  if constexpr (CourseEnvironment<Env>)
    for (int e = 0; e < episodes; ++e) {
      out.displacements.push_back(envs[e].course_position() - start[e]);
      out.reached_first_obstacle.push_back(farthest[e] >= envs[e].first_obstacle_position());
    }
  if (keep_observations)
    for (int e = 0; e < episodes; ++e)
      out.observations.push_back(Eigen::Map<const Matrix>(trace[e].data(), obs_dim, out.lengths[e] + 1));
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
