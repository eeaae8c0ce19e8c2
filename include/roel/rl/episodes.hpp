#pragma once
/// The episode engine: every loop in roel that plays an environment — SAC's collection,
/// evaluation and score, DADS' score, ES' rollouts, the paper's evaluation rollouts, a planner's
/// episodes, a rendered rollout — runs its episodes here, so how episodes run is written once.
///
/// A lockstep batch of environment copies: each round begins an episode on every copy that has
/// none (when asked), lets the driver schedule skills, gathers the copies' observations, makes
/// one batched policy forward over them (features × copies), steps the copies side by side on
/// the job's lanes (exec/lanes.hpp: each copy is its own task, so any lane count gives the same
/// bits) and reports each copy's step in copy order. A sequential loop is a batch of one copy.
/// Randomness is the driver's: it resets each copy from the stream it keeps for it (one stream
/// shared by a sequential loop, a stream per copy for a batch), so the engine never decides
/// what is drawn, or in which order.
///
/// One rule for non-finite numbers (a simulator fault): a non-finite observation is never acted
/// on, and a step whose reward or next observation is non-finite is never used (no transition,
/// its reward counted nowhere); either ends the copy's episode, and the driver's `ended` hears
/// which (EpisodeEnd). Training loops log it as a fault; evaluations count the episode as far
/// as it got.
///
/// What a loop supplies is a driver (`EpisodeDriver`, concepts.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/types.hpp"
#include "roel/exec/lanes.hpp"

namespace roel::rl {

/// Why a copy's episode ended.
enum class EpisodeEnd {
  terminated,                          ///< the environment ended it (a fall, the goal)
  truncated,                           ///< the environment's time limit
  step_limit,                          ///< the loop's own cap on episode steps
  non_finite_observation_before_step,  ///< the observation to act on (after a reset) is not finite
  non_finite_observation,              ///< a step's next observation is not finite (the step is not used)
  non_finite_reward,                   ///< a step's reward is not finite (the step is not used)
};

/// True for the ends that are simulator faults.
constexpr bool is_fault(EpisodeEnd end) noexcept {
  return end == EpisodeEnd::non_finite_observation_before_step || end == EpisodeEnd::non_finite_observation ||
         end == EpisodeEnd::non_finite_reward;
}

/// What a copy's episode has done so far.
struct EpisodeState {
  bool running = false;
  std::int64_t step = 0;      ///< steps used (transitions) in this episode
  double episode_return = 0;  ///< undiscounted sum of their rewards
};

/// One used step of one copy, as the driver's `transition` sees it. The references are valid
/// during the call only.
struct CopyStep {
  int copy;
  ConstVectorRef observation;       ///< s, acted on
  ConstVectorRef skill;             ///< z, acted with
  ConstVectorRef action;            ///< a
  StepResult result;                ///< r and how the step ended
  ConstVectorRef next_observation;  ///< s'
};

/// A lockstep batch of environment copies (see the file comment). The environments are the
/// caller's and must outlive the batch's use.
template <Environment Env>
class EpisodeBatch {
 public:
  EpisodeBatch() = default;
  EpisodeBatch(std::vector<Env*> environments, int skill_dim)
      : environments_(std::move(environments)),
        states_(environments_.size()),
        skills_(Matrix::Zero(skill_dim, static_cast<Eigen::Index>(environments_.size()))),
        observations_(Env::observation_dim, static_cast<Eigen::Index>(environments_.size())),
        round_skills_(skill_dim, static_cast<Eigen::Index>(environments_.size())) {
    if (environments_.empty()) throw Error::invalid("EpisodeBatch", "copies", 0, "at least one environment");
    if (skill_dim < 0) throw Error::invalid("EpisodeBatch", "skill_dim", skill_dim, "0 or more");
    stepping_.reserve(environments_.size());
    results_.reserve(environments_.size());
  }

  int copies() const noexcept { return static_cast<int>(environments_.size()); }
  bool empty() const noexcept { return environments_.empty(); }
  Env& environment(int c) const { return *environments_[static_cast<std::size_t>(c)]; }
  /// True when copy 0 plays on `env` (a loop's own environment).
  bool plays_on(const Env& env) const noexcept { return !environments_.empty() && environments_.front() == &env; }

  const EpisodeState& state(int c) const { return states_[static_cast<std::size_t>(c)]; }
  bool any_running() const noexcept {
    return std::any_of(states_.begin(), states_.end(), [](const EpisodeState& s) { return s.running; });
  }

  /// Continues an episode on copy c that was played elsewhere (a checkpoint's episode rebuilt in
  /// its environment): `state` running, `skill` its skill.
  void continue_episode(int c, EpisodeState state, ConstVectorRef skill) {
    states_[static_cast<std::size_t>(c)] = state;
    skills_.col(c) = skill;
  }
  /// Forgets copy c's episode without a report (its environment was reset by someone else).
  void stop(int c) { states_[static_cast<std::size_t>(c)].running = false; }

  /// One round over copies [0, m): a copy without a running episode begins one first when
  /// `begin_episodes` (else it sits the round out); each copy still running then takes one
  /// step. An episode also ends after `step_limit` steps (> 0). Returns the copies that stepped
  /// (used or faulted steps; a copy refused before acting does not step).
  template <class Driver>
  requires EpisodeDriver<Driver, Env>
  int round(Driver& driver, int m, bool begin_episodes, std::int64_t step_limit = 0) {
    m = std::clamp(m, 0, copies());
    // Begin every episode first, then schedule every skill: a loop that draws both from one
    // stream draws resets before skills, as a batch of episodes started together would.
    if (begin_episodes)
      for (int c = 0; c < m; ++c) {
        auto& s = states_[static_cast<std::size_t>(c)];
        if (s.running) continue;
        auto z = skills_.col(c);
        Eigen::Ref<Vector> skill(z);
        driver.begin(c, environment(c), skill);
        s = {true, 0, 0.0};
      }
    stepping_.clear();
    for (int c = 0; c < m; ++c) {
      auto& s = states_[static_cast<std::size_t>(c)];
      if (!s.running) continue;
      if constexpr (SchedulesSkills<Driver>) {
        auto z = skills_.col(c);
        Eigen::Ref<Vector> skill(z);
        driver.choose(c, s.step, ConstVectorRef(environment(c).observation()), skill);
      }
      const ConstVectorRef o = environment(c).observation();
      if (!o.allFinite()) {  // never act on it
        end(driver, c, EpisodeEnd::non_finite_observation_before_step);
        continue;
      }
      const auto i = static_cast<Eigen::Index>(stepping_.size());
      observations_.col(i) = o;
      round_skills_.col(i) = skills_.col(c);
      stepping_.push_back(c);
    }
    const auto n = static_cast<Eigen::Index>(stepping_.size());
    if (n == 0) return 0;
    driver.act(observations_.leftCols(n), round_skills_.leftCols(n), actions_, std::span<const int>(stepping_));
    if (actions_.rows() != Env::action_dim || actions_.cols() != n)
      throw Error::invalid("EpisodeBatch", "actions",
                           std::to_string(actions_.rows()) + "×" + std::to_string(actions_.cols()),
                           "the driver's actions, action_dim × stepping copies");
    results_.resize(static_cast<std::size_t>(n));
    exec::for_each_task(static_cast<std::size_t>(n), [&](std::size_t i, std::size_t) {
      results_[i] = environment(stepping_[i]).step(actions_.col(static_cast<Eigen::Index>(i)));
    });
    for (Eigen::Index i = 0; i < n; ++i) {
      const int c = stepping_[static_cast<std::size_t>(i)];
      auto& s = states_[static_cast<std::size_t>(c)];
      const StepResult r = results_[static_cast<std::size_t>(i)];
      const ConstVectorRef next = environment(c).observation();
      if (!std::isfinite(r.reward)) {
        end(driver, c, EpisodeEnd::non_finite_reward);
        continue;
      }
      if (!next.allFinite()) {
        end(driver, c, EpisodeEnd::non_finite_observation);
        continue;
      }
      s.episode_return += r.reward;
      ++s.step;
      driver.transition(CopyStep{c, observations_.col(i), round_skills_.col(i), actions_.col(i), r, next});
      if (r.terminated)
        end(driver, c, EpisodeEnd::terminated);
      else if (r.truncated)
        end(driver, c, EpisodeEnd::truncated);
      else if (step_limit > 0 && s.step >= step_limit)
        end(driver, c, EpisodeEnd::step_limit);
    }
    return static_cast<int>(n);
  }

 private:
  template <class Driver>
  void end(Driver& driver, int c, EpisodeEnd why) {
    auto& s = states_[static_cast<std::size_t>(c)];
    s.running = false;
    if constexpr (HearsEpisodeEnds<Driver>) driver.ended(c, std::as_const(s), why);
  }

  std::vector<Env*> environments_;
  std::vector<EpisodeState> states_;
  Matrix skills_;                       ///< skill_dim × copies: each copy's current skill
  Matrix observations_, round_skills_;  ///< the round's stepping copies, in copy order
  Matrix actions_;
  std::vector<int> stepping_;
  std::vector<StepResult> results_;
};

/// One episode on every copy of `batch`, in lockstep, until each has ended (at most
/// `step_limit` steps each, when > 0).
template <Environment Env, class Driver>
requires EpisodeDriver<Driver, Env>
void play_to_end(EpisodeBatch<Env>& batch, Driver& driver, std::int64_t step_limit = 0) {
  batch.round(driver, batch.copies(), /*begin_episodes=*/true, step_limit);
  while (batch.any_running()) batch.round(driver, batch.copies(), /*begin_episodes=*/false, step_limit);
}

/// `episodes` episodes one after another on `env` (a batch of one copy), each at most
/// `step_limit` steps when > 0.
template <Environment Env, class Driver>
requires EpisodeDriver<Driver, Env>
void play_episodes(Env& env, int skill_dim, int episodes, Driver& driver, std::int64_t step_limit = 0) {
  EpisodeBatch<Env> batch({&env}, skill_dim);
  for (int e = 0; e < episodes; ++e) play_to_end(batch, driver, step_limit);
}

}  // namespace roel::rl
