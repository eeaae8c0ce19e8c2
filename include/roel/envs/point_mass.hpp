#pragma once
/// PointMass — a 2-D point under velocity control in a square box, evolvable like the walker.
///
/// It exists so that DADS skill-discovery tests and POET-loop tests run in seconds: a step is a
/// handful of float operations, yet the environment has everything POET needs of an
/// `EvolvableEnvironment` (an encoding that mutates, serializes, compares and names itself)
/// and something for skills to differ in (where the point goes, what walls stop it).
///
/// Dynamics are first order: the action is a velocity command, there is no momentum, so the
/// position alone is the Markov state and the observation is just (x, y) in world units
/// (origin at the box centre). That is exactly the "x–y" state DADS's skill dynamics predicts
/// in its point-mass experiments, and two numbers keep the networks of fast tests tiny.
///
/// Walls are axis-aligned segments. Motion is resolved one axis at a time — x against the
/// vertical walls, then y against the horizontal ones — and stopped just short of the first
/// wall it would cross, so the point slides along a wall it meets at an angle. Simple,
/// deterministic, no allocation per step.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/json.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/settings.hpp"
#include "roel/core/types.hpp"

namespace roel::envs {

/// An axis-aligned wall segment, in box-relative coordinates ([−1, 1] spans the box), so walls
/// scale with the box when mutation resizes it and can never end up outside it.
struct PointMassWall {
  enum class Orientation { horizontal, vertical };
  /// Horizontal: the line y = position, spanning x ∈ [from, to]; vertical: x = position, y ∈ [from, to].
  Orientation orientation = Orientation::horizontal;
  double position = 0.0;
  double from = -0.5;
  double to = 0.5;

  bool operator==(const PointMassWall&) const = default;

  static constexpr const char* settings_name = "PointMass wall";
  static constexpr bool settings_complete = true;
  template <class F>
  static void for_each_setting(F&& f) {
    f("orientation", &PointMassWall::orientation, "horizontal (y = position) or vertical (x = position)");
    f("position", &PointMassWall::position, "box-relative coordinate of the line");
    f("from", &PointMassWall::from, "box-relative start along the line");
    f("to", &PointMassWall::to, "box-relative end along the line");
  }
  /// The ranges are PointMassEncoding's to check: it names the wall (walls[i]).
  void validate(const std::string&) const {}
};

}  // namespace roel::envs

template <>
struct roel::SettingChoices<roel::envs::PointMassWall::Orientation> {
  using Orientation = envs::PointMassWall::Orientation;
  static constexpr std::array<std::pair<Orientation, const char*>, 2> values{
      {{Orientation::horizontal, "horizontal"}, {Orientation::vertical, "vertical"}}};
};

namespace roel::envs {

/// The goal region: a disc, centre and radius box-relative like the walls. Extrinsic learners
/// (SAC on `ExtrinsicReward`, ES) are rewarded for reaching it; DADS ignores it.
struct PointMassGoal {
  double x = 0.6;
  double y = 0.6;
  double radius = 0.15;

  bool operator==(const PointMassGoal&) const = default;

  static constexpr const char* settings_name = "PointMass goal";
  static constexpr bool settings_complete = true;
  template <class F>
  static void for_each_setting(F&& f) {
    f("x", &PointMassGoal::x, "box-relative centre x");
    f("y", &PointMassGoal::y, "box-relative centre y");
    f("radius", &PointMassGoal::radius, "box-relative radius");
  }
  /// The ranges are PointMassEncoding's to check (goal.x, ...).
  void validate(const std::string&) const {}
};

/// The PointMass environment encoding (POET's EE): box size, friction, walls and goal.
///
/// The valid domain of every field is given by the constants below; `validate` enforces it in
/// one place (the constructor of `PointMass` and `from_json` call it) and `mutate` stays inside
/// it. Mutated values are rounded to a 0.01 grid so names and JSON stay readable.
struct PointMassEncoding {
  static constexpr double min_box_size = 1.0;  ///< world units, side length
  static constexpr double max_box_size = 6.0;
  static constexpr double max_friction = 0.9;  ///< fraction of the commanded velocity lost
  static constexpr double min_goal_radius = 0.05;
  static constexpr double max_goal_radius = 0.5;
  static constexpr std::size_t max_walls = 8;
  static constexpr double min_wall_length = 0.05;  ///< box-relative, enforced by mutation only

  // Mutation step bounds: each perturbation is uniform in ±step, then rounded and clamped.
  static constexpr double box_size_step = 0.25;
  static constexpr double friction_step = 0.1;
  static constexpr double goal_centre_step = 0.1;
  static constexpr double goal_radius_step = 0.05;
  static constexpr double wall_step = 0.1;
  static constexpr double max_new_wall_length = 0.6;

  double box_size = 2.0;  ///< side length of the square box in world units
  double friction = 0.0;  ///< velocity = (1 − friction) · max_step_distance · action
  std::vector<PointMassWall> walls;
  PointMassGoal goal;

  bool operator==(const PointMassEncoding&) const = default;

  /// The encoding as a settings table (core/settings.hpp): its JSON. Every key is required (an
  /// encoding names one environment; a missing field must not become a default), except that
  /// an absent wall list is no walls.
  static constexpr const char* settings_name = "PointMassEncoding";
  template <class F>
  static void for_each_setting(F&& f) {
    f("box_size", &PointMassEncoding::box_size, "side length of the square box in world units");
    f("friction", &PointMassEncoding::friction, "share of the commanded velocity lost");
    f("goal", &PointMassEncoding::goal, "the goal disc {x, y, radius}");
    f("walls", &PointMassEncoding::walls, "walls [{orientation, position, from, to}]");
  }

  /// Throws `roel::Error` naming the first field outside its domain (`where` prefixes it).
  void validate(std::string_view where = "PointMassEncoding") const {
    auto in_range = [&](std::string_view key, double value, double lo, double hi) {
      // Written as !(lo <= v <= hi) so that NaN fails too.
      if (!(value >= lo && value <= hi))
        throw Error::invalid(where, key, value, "a number in [" + format_number(lo) + ", " + format_number(hi) + "]");
    };
    in_range("box_size", box_size, min_box_size, max_box_size);
    in_range("friction", friction, 0.0, max_friction);
    in_range("goal.x", goal.x, -1.0, 1.0);
    in_range("goal.y", goal.y, -1.0, 1.0);
    in_range("goal.radius", goal.radius, min_goal_radius, max_goal_radius);
    if (walls.size() > max_walls)
      throw Error::invalid(where, "walls", std::to_string(walls.size()) + " walls",
                           "at most " + std::to_string(max_walls));
    for (std::size_t i = 0; i < walls.size(); ++i) {
      const std::string key = "walls[" + std::to_string(i) + "]";
      in_range(key + ".position", walls[i].position, -1.0, 1.0);
      in_range(key + ".from", walls[i].from, -1.0, 1.0);
      in_range(key + ".to", walls[i].to, -1.0, 1.0);
      if (!(walls[i].from < walls[i].to))
        throw Error::invalid(where, key + ".to", walls[i].to,
                             "a number above 'from' = " + format_number(walls[i].from));
    }
  }

  /// A child differing from this encoding in at least one field. Each gene (box size,
  /// friction, goal, walls) is perturbed with probability 1/2 by a bounded step; the walls gene
  /// adds a wall (length ≤ max_new_wall_length), moves/stretches one, or removes one.
  PointMassEncoding mutate(Rng& rng) const {
    PointMassEncoding child = *this;
    for (int attempt = 0; attempt < 64 && child == *this; ++attempt) {
      if (rng.uniform() < 0.5) child.box_size = step(child.box_size, box_size_step, min_box_size, max_box_size, rng);
      if (rng.uniform() < 0.5) child.friction = step(child.friction, friction_step, 0.0, max_friction, rng);
      if (rng.uniform() < 0.5) {
        child.goal.x = step(child.goal.x, goal_centre_step, -1.0, 1.0, rng);
        child.goal.y = step(child.goal.y, goal_centre_step, -1.0, 1.0, rng);
        child.goal.radius = step(child.goal.radius, goal_radius_step, min_goal_radius, max_goal_radius, rng);
      }
      if (rng.uniform() < 0.5) mutate_walls(child.walls, rng);
    }
    // Every draw above can be clamped to no change only at a bound, and each gene has a free
    // direction, so 64 attempts practically always succeed; this keeps the contract anyway.
    if (child == *this)
      child.friction =
          friction < max_friction / 2 ? quantize(friction + friction_step) : quantize(friction - friction_step);
    return child;
  }

  /// Stable and readable: the scalar fields, the wall count, and a hash of the canonical JSON
  /// (so encodings that print alike but differ, e.g. in a wall, get different names).
  std::string name() const {
    const PointMassEncoding e = canonical();
    char text[128];
    std::snprintf(text, sizeof text, "pm_b%.2f_f%.2f_g%+.2f%+.2fr%.2f_w%zu_%012llx", e.box_size, e.friction, e.goal.x,
                  e.goal.y, e.goal.radius, e.walls.size(),
                  static_cast<unsigned long long>(fnv1a(e.to_json()) & 0xFFFFFFFFFFFFull));
    return text;
  }

  /// Canonical JSON: sorted keys, shortest round-trip numbers (from_json(to_json()) == *this).
  std::string to_json() const { return settings_to_json(canonical()).dump(); }

  /// This encoding with every −0 as 0: −0 == 0, so the two are one encoding with one name and
  /// one JSON (as TerrainEncoding reads them); mutation's rounding makes −0 from −0.004.
  PointMassEncoding canonical() const {
    PointMassEncoding e = *this;
    for (double* x : {&e.box_size, &e.friction, &e.goal.x, &e.goal.y, &e.goal.radius})
      if (*x == 0.0) *x = 0.0;
    for (auto& wall : e.walls)
      for (double* x : {&wall.position, &wall.from, &wall.to})
        if (*x == 0.0) *x = 0.0;
    return e;
  }

  /// Parses and validates; unknown keys are refused too (a typo must not silently become a
  /// default). Throws `roel::Error` naming the key, the value found and what was expected.
  static PointMassEncoding from_json(const std::string& text) {
    nlohmann::json json;
    try {
      json = parse_json(text, settings_name);
    } catch (const nlohmann::json::exception& error) {  // parse_error, or out_of_range for a number overflow
      throw Error(std::string(settings_name) + ": not valid JSON: " + error.what());
    }
    if (!json.is_object()) throw Error::invalid(settings_name, "<root>", json.dump(), "a JSON object");
    for (const char* key : {"box_size", "friction", "goal"})
      if (!json.contains(key)) throw Error::invalid(settings_name, key, "(missing)", "a value");
    return settings_from_json<PointMassEncoding>(json, settings_name);
  }

  /// Rounds to the 0.01 grid mutation works on. x·100 then ÷100 (not ×0.01) so that grid
  /// values come out as the nearest double to their decimal (0.7, not 0.7000000000000001).
  static double quantize(double x) { return std::round(x * 100.0) / 100.0; }

 private:
  static double step(double value, double size, double lo, double hi, Rng& rng) {
    return std::clamp(quantize(value + rng.uniform(-size, size)), lo, hi);
  }

  static void mutate_walls(std::vector<PointMassWall>& walls, Rng& rng) {
    const double choice = rng.uniform();
    if (walls.empty() || (choice < 1.0 / 3.0 && walls.size() < max_walls)) {
      PointMassWall wall;
      wall.orientation =
          rng.uniform() < 0.5 ? PointMassWall::Orientation::horizontal : PointMassWall::Orientation::vertical;
      wall.position = quantize(rng.uniform(-0.8, 0.8));
      const double centre = rng.uniform(-0.6, 0.6);
      const double half = rng.uniform(min_wall_length, max_new_wall_length / 2);
      wall.from = std::max(-1.0, quantize(centre - half));
      wall.to = std::min(1.0, quantize(centre + half));
      walls.push_back(wall);
    } else if (choice < 2.0 / 3.0 || walls.size() == 1) {
      // Move or stretch one wall; keep it at least min_wall_length long.
      auto& wall = walls[static_cast<std::size_t>(rng.integer(0, static_cast<std::int64_t>(walls.size()) - 1))];
      wall.position = step(wall.position, wall_step, -1.0, 1.0, rng);
      const double from = step(wall.from, wall_step, -1.0, 1.0, rng);
      const double to = step(wall.to, wall_step, -1.0, 1.0, rng);
      if (to - from >= min_wall_length - 1e-9) {
        wall.from = from;
        wall.to = to;
      }
    } else {
      walls.erase(walls.begin() + rng.integer(0, static_cast<std::int64_t>(walls.size()) - 1));
    }
  }

  static std::string format_number(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", x);
    return text;
  }

  static std::uint64_t fnv1a(std::string_view bytes) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ull;
    return h;
  }
};

/// Hand-designed novelty metric (original POET): Euclidean distance between the feature vectors
/// (box size, friction, goal x, goal y, goal radius, wall count, total wall length). Walls enter
/// as count and total length because a wall list has no fixed order to compare element-wise.
inline double distance(const PointMassEncoding& a, const PointMassEncoding& b) {
  auto features = [](const PointMassEncoding& e) {
    double length = 0.0;
    for (const auto& wall : e.walls) length += wall.to - wall.from;
    return std::array<double, 7>{
        e.box_size, e.friction, e.goal.x, e.goal.y, e.goal.radius, static_cast<double>(e.walls.size()), length};
  };
  const auto fa = features(a), fb = features(b);
  double sum = 0.0;
  for (std::size_t i = 0; i < fa.size(); ++i) sum += (fa[i] - fb[i]) * (fa[i] - fb[i]);
  return std::sqrt(sum);
}

/// Settings of a PointMass that are not evolved (they define the task family, not one task).
struct PointMassOptions {
  int episode_steps = 100;          ///< truncation limit
  double max_step_distance = 0.05;  ///< world units moved per step at |action| = 1, friction 0
  double start_noise = 0.05;        ///< start position is uniform in ±start_noise around the centre
  bool terminate_in_goal = false;   ///< end the episode (terminated) on entering the goal

  void validate() const {
    constexpr std::string_view where = "PointMassOptions";
    if (episode_steps < 1) throw Error::invalid(where, "episode_steps", episode_steps, "≥ 1");
    if (!(max_step_distance > 0.0 && std::isfinite(max_step_distance)))
      throw Error::invalid(where, "max_step_distance", max_step_distance, "a finite number > 0");
    if (!(start_noise >= 0.0 && std::isfinite(start_noise)))
      throw Error::invalid(where, "start_noise", start_noise, "a finite number ≥ 0");
  }
};

/// The PointMass environment (see the file comment). Models `EvolvableEnvironment`.
///
/// Reward per step: +1 while inside the goal disc, otherwise −(distance to the goal centre) /
/// box_size — dense, so extrinsic learners get a gradient, and normalized by the box so scores
/// of evolved environments of different sizes are comparable (POET's minimal criterion and
/// PATA-EC compare them).
class PointMass {
 public:
  using Encoding = PointMassEncoding;
  using Options = PointMassOptions;
  using Observation = Eigen::Matrix<float, 2, 1>;

  static constexpr int observation_dim = 2;  ///< (x, y) in world units, origin at the centre
  static constexpr int action_dim = 2;       ///< velocity command in [−1, 1]², clipped

  /// `seed` is accepted for the `EvolvableEnvironment` shape; a PointMass world is fully
  /// determined by its encoding (no generated terrain), so nothing is drawn from it.
  PointMass(const PointMassEncoding& encoding, std::uint64_t seed, Options options = {})
      : encoding_(encoding), seed_(seed), options_(options) {
    encoding_.validate("PointMass: encoding");
    options_.validate();
    half_size_ = static_cast<float>(encoding_.box_size / 2);
    speed_ = static_cast<float>((1.0 - encoding_.friction) * options_.max_step_distance);
    goal_ = Observation(static_cast<float>(encoding_.goal.x) * half_size_,
                        static_cast<float>(encoding_.goal.y) * half_size_);
    goal_radius_ = static_cast<float>(encoding_.goal.radius) * half_size_;
    for (const auto& wall : encoding_.walls) {
      const WorldWall w{static_cast<float>(wall.position) * half_size_, static_cast<float>(wall.from) * half_size_,
                        static_cast<float>(wall.to) * half_size_};
      (wall.orientation == PointMassWall::Orientation::vertical ? vertical_walls_ : horizontal_walls_).push_back(w);
    }
    observation_.setZero();
  }

  /// Starts an episode at the centre plus uniform noise in ±start_noise (drawn from `rng`).
  void reset(Rng& rng) {
    const float noise = static_cast<float>(options_.start_noise);
    float x = static_cast<float>(rng.uniform(-1.0, 1.0)) * noise;
    float y = static_cast<float>(rng.uniform(-1.0, 1.0)) * noise;
    // A start exactly on a wall's line would let the first move pass through it (the crossing
    // test needs a side); push it off by the margin. Only matters for start_noise = 0.
    for (const auto& w : vertical_walls_)
      if (y >= w.lo && y <= w.hi && std::abs(x - w.line) < wall_margin)
        x = x < w.line ? w.line - wall_margin : w.line + wall_margin;
    for (const auto& w : horizontal_walls_)
      if (x >= w.lo && x <= w.hi && std::abs(y - w.line) < wall_margin)
        y = y < w.line ? w.line - wall_margin : w.line + wall_margin;
    observation_ = Observation(x, y);
    steps_ = 0;
    running_ = true;
  }

  /// Moves by (1 − friction) · max_step_distance · clip(action, −1, 1), stopped by walls and
  /// the box. Throws `roel::Error` on a wrong-sized or non-finite action, or when no episode
  /// is running (before `reset`, after termination or truncation).
  StepResult step(ConstVectorRef action) {
    if (action.size() != action_dim) throw Error::invalid("PointMass::step", "action size", action.size(), "2");
    if (!std::isfinite(action[0]) || !std::isfinite(action[1]))
      throw Error::invalid("PointMass::step", "action", std::to_string(action[0]) + ", " + std::to_string(action[1]),
                           "finite numbers");
    if (!running_) throw Error("PointMass::step: no episode running; call reset() first");

    const float dx = speed_ * std::clamp(action[0], -1.0f, 1.0f);
    const float dy = speed_ * std::clamp(action[1], -1.0f, 1.0f);
    float x = observation_[0], y = observation_[1];
    x = std::clamp(move_along(x, dx, y, vertical_walls_), -half_size_, half_size_);
    y = std::clamp(move_along(y, dy, x, horizontal_walls_), -half_size_, half_size_);
    observation_ = Observation(x, y);
    ++steps_;

    StepResult result;
    const float goal_distance = (observation_ - goal_).norm();
    const bool in_goal = goal_distance <= goal_radius_;
    result.reward = in_goal ? 1.0f : -goal_distance / (2 * half_size_);
    result.terminated = in_goal && options_.terminate_in_goal;
    result.truncated = !result.terminated && steps_ >= options_.episode_steps;
    running_ = !(result.terminated || result.truncated);
    return result;
  }

  /// The current (x, y), valid after `reset` and each `step`.
  const Observation& observation() const noexcept { return observation_; }
  const PointMassEncoding& encoding() const noexcept { return encoding_; }
  const Options& options() const noexcept { return options_; }
  std::uint64_t seed() const noexcept { return seed_; }
  int step_count() const noexcept { return steps_; }
  /// Half the box side in world units: the box is [−h, h]².
  float half_size() const noexcept { return half_size_; }

  /// Motion stops this far (world units) in front of a wall, so the point always has a side.
  static constexpr float wall_margin = 1e-4f;

 private:
  struct WorldWall {
    float line, lo, hi;  // the wall's coordinate across the motion axis and its extent along it
  };

  // Moves `from` by `delta` along one axis; `across` is the other coordinate, which decides
  // whether a wall's extent covers the path. Stops short of the nearest wall crossed.
  static float move_along(float from, float delta, float across, const std::vector<WorldWall>& walls) noexcept {
    float to = from + delta;
    for (const auto& w : walls) {
      if (across < w.lo || across > w.hi) continue;
      if (delta > 0 && from < w.line && to >= w.line)
        to = std::max(from, w.line - wall_margin);
      else if (delta < 0 && from > w.line && to <= w.line)
        to = std::min(from, w.line + wall_margin);
    }
    return to;
  }

  PointMassEncoding encoding_;
  std::uint64_t seed_;
  Options options_;
  float half_size_ = 1.0f;
  float speed_ = 0.0f;
  Observation goal_ = Observation::Zero();
  float goal_radius_ = 0.0f;
  std::vector<WorldWall> vertical_walls_, horizontal_walls_;
  Observation observation_;
  int steps_ = 0;
  bool running_ = false;
};

static_assert(EvolvableEnvironment<PointMass>);

}  // namespace roel::envs
