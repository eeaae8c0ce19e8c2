#pragma once
/// Gym's Pendulum-v1 (the classic swing-up), as a roel::Environment.
///
/// The standard sanity check for continuous-control SAC and the task of the RLtools speed
/// anchor (swing-up in ≈ 2–2.6 s). Dynamics, reward, start distribution and time limit follow
/// gym/gymnasium's `pendulum.py` exactly:
///   u  = clip(2·a, −2, 2)                               (action a ∈ [−1, 1], torque ±2)
///   r  = −(θ_norm² + 0.1·θ̇² + 0.001·u²)                 (cost of the state *before* the step)
///   θ̇' = clip(θ̇ + (3g/(2l)·sin θ + 3/(m l²)·u)·dt, −8, 8)
///   θ' = θ + θ̇'·dt
///   observation [cos θ, sin θ, θ̇], start θ ~ U(−π, π), θ̇ ~ U(−1, 1), truncated after 200 steps,
///   never terminated (so a learner bootstraps through every episode end).
/// The state is kept in double so trajectories match the Python reference step for step.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"

namespace roel::envs {

/// Pendulum-v1: swing a torque-limited pendulum up and keep it upright.
class Pendulum {
 public:
  static constexpr int observation_dim = 3;
  static constexpr int action_dim = 1;
  static constexpr int max_episode_steps = 200;
  static constexpr double max_speed = 8.0;
  static constexpr double max_torque = 2.0;
  static constexpr double dt_seconds = 0.05;
  static constexpr double gravity = 10.0;
  static constexpr double mass = 1.0;
  static constexpr double length = 1.0;

  Pendulum() : observation_(Vector::Zero(observation_dim)) { write_observation(); }

  /// Starts an episode: θ ~ U(−π, π), θ̇ ~ U(−1, 1) from `rng`.
  void reset(Rng& rng) {
    angle_ = rng.uniform(-std::numbers::pi, std::numbers::pi);
    angular_velocity_ = rng.uniform(-1.0, 1.0);
    steps_ = 0;
    write_observation();
  }

  /// Applies torque 2·action[0] (clipped to ±2) for one 0.05 s step.
  StepResult step(ConstVectorRef action) {
    if (action.size() != action_dim) throw Error::invalid("Pendulum::step", "action size", action.size(), "1");
    const double a = static_cast<double>(action[0]);
    // A NaN torque would silently poison the state (and every later observation).
    if (!std::isfinite(a)) throw Error::invalid("Pendulum::step", "action[0]", a, "a finite value in [-1, 1]");
    const double u = std::clamp(max_torque * a, -max_torque, max_torque);
    const double theta = normalized_angle(angle_);
    const double cost = theta * theta + 0.1 * angular_velocity_ * angular_velocity_ + 0.001 * u * u;
    double velocity =
        angular_velocity_ +
        (3.0 * gravity / (2.0 * length) * std::sin(angle_) + 3.0 / (mass * length * length) * u) * dt_seconds;
    velocity = std::clamp(velocity, -max_speed, max_speed);
    angle_ += velocity * dt_seconds;
    angular_velocity_ = velocity;
    ++steps_;
    write_observation();
    return {static_cast<float>(-cost), false, steps_ >= max_episode_steps};
  }

  /// [cos θ, sin θ, θ̇] of the current state.
  const Vector& observation() const noexcept { return observation_; }

  double angle() const noexcept { return angle_; }
  double angular_velocity() const noexcept { return angular_velocity_; }
  int episode_steps() const noexcept { return steps_; }

  /// Sets the state directly (tests compare against hand-computed dynamics).
  void set_state(double angle, double angular_velocity) {
    angle_ = angle;
    angular_velocity_ = angular_velocity;
    write_observation();
  }

  /// θ wrapped into [−π, π), as gym's angle_normalize ((x + π) mod 2π − π, Python's mod).
  static double normalized_angle(double x) noexcept {
    constexpr double two_pi = 2.0 * std::numbers::pi;
    double y = std::fmod(x + std::numbers::pi, two_pi);
    if (y < 0) y += two_pi;
    return y - std::numbers::pi;
  }

 private:
  void write_observation() noexcept {
    observation_[0] = static_cast<float>(std::cos(angle_));
    observation_[1] = static_cast<float>(std::sin(angle_));
    observation_[2] = static_cast<float>(angular_velocity_);
  }

  double angle_ = 0.0;
  double angular_velocity_ = 0.0;
  int steps_ = 0;
  Vector observation_;
};

static_assert(Environment<Pendulum>);

}  // namespace roel::envs
