// PointMass: dynamics, walls, reward, episode limits, input checks, and its evolvable encoding.
#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <set>
#include <string>
#include <vector>

#include <roel/envs/point_mass.hpp>

#include "support/count_allocations.hpp"  // so a test can check that step() allocates nothing
#include "support/error_message.hpp"
using roel::testing::allocations;
using roel::testing::error_message;

namespace {

using roel::envs::PointMass;
using roel::envs::PointMassEncoding;
using roel::envs::PointMassWall;
using Vec2 = Eigen::Vector2f;

// A PointMass already reset, started exactly at the centre (no noise) unless options say otherwise.
PointMass centred(const PointMassEncoding& encoding = {}, roel::envs::PointMassOptions options = {}) {
  options.start_noise = 0.0;
  PointMass env(encoding, 0, options);
  roel::Rng rng(1);
  env.reset(rng);
  return env;
}

PointMassWall vertical(double x, double from, double to) { return {PointMassWall::Orientation::vertical, x, from, to}; }
PointMassWall horizontal(double y, double from, double to) {
  return {PointMassWall::Orientation::horizontal, y, from, to};
}

}  // namespace

TEST_CASE("reset starts near the centre, within start_noise") {
  PointMass env(PointMassEncoding{}, 0, {.start_noise = 0.1});
  roel::Rng rng(7);
  std::set<float> xs;
  for (int i = 0; i < 50; ++i) {
    env.reset(rng);
    CHECK(std::abs(env.observation()[0]) <= 0.1f);
    CHECK(std::abs(env.observation()[1]) <= 0.1f);
    xs.insert(env.observation()[0]);
  }
  CHECK(xs.size() > 40);  // the noise really comes from the rng
}

TEST_CASE("a velocity command moves the point by max_step_distance per step") {
  auto env = centred({}, {.max_step_distance = 0.05});
  env.step(Vec2(1.0f, -0.5f));
  CHECK(env.observation()[0] == doctest::Approx(0.05));
  CHECK(env.observation()[1] == doctest::Approx(-0.025));
  env.step(Vec2(1.0f, -0.5f));
  CHECK(env.observation()[0] == doctest::Approx(0.10));
}

TEST_CASE("actions outside [-1, 1] are clipped") {
  auto env = centred({}, {.max_step_distance = 0.05});
  env.step(Vec2(10.0f, -3.0f));
  CHECK(env.observation()[0] == doctest::Approx(0.05));
  CHECK(env.observation()[1] == doctest::Approx(-0.05));
}

TEST_CASE("friction scales the displacement by 1 - friction") {
  PointMassEncoding slippery, sticky;
  sticky.friction = 0.6;
  auto a = centred(slippery), b = centred(sticky);
  a.step(Vec2(1.0f, 1.0f));
  b.step(Vec2(1.0f, 1.0f));
  CHECK(b.observation()[0] == doctest::Approx(0.4 * a.observation()[0]));
  CHECK(b.observation()[1] == doctest::Approx(0.4 * a.observation()[1]));
}

TEST_CASE("the box bounds hold against a sustained push") {
  PointMassEncoding enc;
  enc.box_size = 3.0;
  auto env = centred(enc, {.episode_steps = 200, .max_step_distance = 0.1});
  for (int i = 0; i < 100; ++i) env.step(Vec2(1.0f, -1.0f));
  CHECK(env.observation()[0] == doctest::Approx(1.5));
  CHECK(env.observation()[1] == doctest::Approx(-1.5));
}

TEST_CASE("a vertical wall stops motion just short of it") {
  PointMassEncoding enc;  // box 2: wall at x = 0.3 · 1 = 0.3 world units
  enc.walls = {vertical(0.3, -0.5, 0.5)};
  auto env = centred(enc, {.max_step_distance = 0.07});
  for (int i = 0; i < 20; ++i) env.step(Vec2(1.0f, 0.0f));
  CHECK(env.observation()[0] < 0.3f);
  CHECK(env.observation()[0] == doctest::Approx(0.3 - PointMass::wall_margin).epsilon(1e-6));
}

TEST_CASE("a horizontal wall stops motion from either side") {
  PointMassEncoding enc;
  enc.walls = {horizontal(-0.2, -1.0, 1.0)};
  auto env = centred(enc);
  for (int i = 0; i < 40; ++i) env.step(Vec2(0.0f, -1.0f));
  CHECK(env.observation()[1] > -0.2f);
  CHECK(env.observation()[1] == doctest::Approx(-0.2 + PointMass::wall_margin).epsilon(1e-6));
}

TEST_CASE("the point slides along a wall it meets at an angle") {
  PointMassEncoding enc;
  enc.walls = {vertical(0.2, -1.0, 1.0)};
  auto env = centred(enc, {.max_step_distance = 0.05});
  for (int i = 0; i < 10; ++i) env.step(Vec2(1.0f, 1.0f));
  CHECK(env.observation()[0] < 0.2f);
  CHECK(env.observation()[1] == doctest::Approx(0.5));  // y kept moving at full speed
}

TEST_CASE("a wall does not block motion that passes beyond its end") {
  PointMassEncoding enc;
  enc.walls = {vertical(0.2, 0.5, 1.0)};  // covers y ∈ [0.5, 1] only; the point moves at y = 0
  auto env = centred(enc);
  for (int i = 0; i < 10; ++i) env.step(Vec2(1.0f, 0.0f));
  CHECK(env.observation()[0] == doctest::Approx(0.5));
}

TEST_CASE("walls scale with the box size") {
  PointMassEncoding enc;
  enc.box_size = 4.0;  // half size 2: the wall at 0.3 sits at x = 0.6
  enc.walls = {vertical(0.3, -1.0, 1.0)};
  auto env = centred(enc, {.episode_steps = 200});
  for (int i = 0; i < 100; ++i) env.step(Vec2(1.0f, 0.0f));
  CHECK(env.observation()[0] == doctest::Approx(0.6 - PointMass::wall_margin).epsilon(1e-6));
}

TEST_CASE("reward is minus the box-normalized goal distance outside the goal") {
  PointMassEncoding enc;
  enc.box_size = 4.0;
  enc.goal = {0.5, 0.0, 0.1};  // centre (1, 0) world, radius 0.2
  auto env = centred(enc, {.max_step_distance = 0.1});
  const auto result = env.step(Vec2(0.0f, 1.0f));  // at (0, 0.1)
  CHECK(result.reward == doctest::Approx(-std::sqrt(1.0 + 0.01) / 4.0));
}

TEST_CASE("reward is +1 inside the goal") {
  PointMassEncoding enc;
  enc.goal = {0.1, 0.0, 0.1};  // centre (0.1, 0), radius 0.1
  auto env = centred(enc, {.max_step_distance = 0.1});
  CHECK(env.step(Vec2(1.0f, 0.0f)).reward == doctest::Approx(1.0));
}

TEST_CASE("terminate_in_goal ends the episode on entering the goal") {
  PointMassEncoding enc;
  enc.goal = {0.3, 0.0, 0.05};
  auto env = centred(enc, {.max_step_distance = 0.1, .terminate_in_goal = true});
  CHECK_FALSE(env.step(Vec2(1.0f, 0.0f)).terminated);
  CHECK_FALSE(env.step(Vec2(1.0f, 0.0f)).terminated);
  const auto result = env.step(Vec2(1.0f, 0.0f));
  CHECK(result.terminated);
  CHECK_FALSE(result.truncated);
}

TEST_CASE("the goal does not terminate the episode by default") {
  PointMassEncoding enc;
  enc.goal = {0.0, 0.0, 0.2};
  auto env = centred(enc);
  const auto result = env.step(Vec2(0.0f, 0.0f));
  CHECK(result.reward == 1.0f);
  CHECK_FALSE(result.terminated);
}

TEST_CASE("the episode truncates at episode_steps and not before") {
  auto env = centred({}, {.episode_steps = 7});
  for (int i = 1; i < 7; ++i) CHECK_FALSE(env.step(Vec2(0.3f, 0.1f)).truncated);
  const auto last = env.step(Vec2(0.3f, 0.1f));
  CHECK(last.truncated);
  CHECK_FALSE(last.terminated);
  CHECK(env.step_count() == 7);
}

TEST_CASE("stepping after the episode ended throws until reset") {
  auto env = centred({}, {.episode_steps = 1});
  env.step(Vec2(0.0f, 0.0f));
  CHECK(error_message([&] { env.step(Vec2(0.0f, 0.0f)); }).find("reset") != std::string::npos);
  roel::Rng rng(2);
  env.reset(rng);
  CHECK_NOTHROW(env.step(Vec2(0.0f, 0.0f)));
}

TEST_CASE("stepping before reset throws") {
  PointMass env(PointMassEncoding{}, 0);
  CHECK_THROWS_AS(env.step(Vec2(0.0f, 0.0f)), roel::Error);
}

TEST_CASE("a non-finite action is refused with roel::Error") {
  auto env = centred();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  CHECK(error_message([&] { env.step(Vec2(nan, 0.0f)); }).find("finite") != std::string::npos);
  CHECK_THROWS_AS(env.step(Vec2(0.0f, -inf)), roel::Error);
  CHECK(env.observation() == Vec2(0.0f, 0.0f));  // the refused actions moved nothing
}

TEST_CASE("an action of the wrong size is refused") {
  auto env = centred();
  CHECK_THROWS_AS(env.step(Eigen::Vector3f(0.0f, 0.0f, 0.0f)), roel::Error);
}

TEST_CASE("the same seed and actions give identical trajectories") {
  PointMassEncoding enc;
  enc.walls = {vertical(0.1, -0.4, 0.4), horizontal(0.3, -1.0, 0.0)};
  enc.friction = 0.3;
  auto run = [&](std::uint64_t seed) {
    PointMass env(enc, 0);
    roel::Rng rng(seed), actions(99);
    env.reset(rng);
    std::vector<float> trace;
    for (int i = 0; i < 100; ++i) {
      const Vec2 a(static_cast<float>(actions.uniform(-1, 1)), static_cast<float>(actions.uniform(-1, 1)));
      trace.push_back(env.step(a).reward);
      trace.push_back(env.observation()[0]);
      trace.push_back(env.observation()[1]);
    }
    return trace;
  };
  CHECK(run(5) == run(5));
  CHECK(run(5) != run(6));
}

TEST_CASE("step makes no heap allocation") {
  PointMassEncoding enc;
  enc.walls = {vertical(0.1, -0.4, 0.4), horizontal(0.3, -1.0, 0.0)};
  auto env = centred(enc);
  const Vec2 action(0.7f, -0.2f);
  const long before = allocations.load();
  for (int i = 0; i < 50; ++i) env.step(action);
  CHECK(allocations.load() == before);
}

TEST_CASE("mutation keeps every child inside the encoding's domain") {
  roel::Rng rng(11);
  PointMassEncoding enc;
  for (int i = 0; i < 2000; ++i) {
    enc = enc.mutate(rng);
    REQUIRE_NOTHROW(enc.validate());
    REQUIRE(enc.walls.size() <= PointMassEncoding::max_walls);
  }
}

TEST_CASE("mutation always changes the encoding") {
  roel::Rng rng(12);
  PointMassEncoding enc;
  enc.friction = PointMassEncoding::max_friction;  // start at bounds so clamping is exercised
  enc.box_size = PointMassEncoding::min_box_size;
  for (int i = 0; i < 500; ++i) {
    const auto child = enc.mutate(rng);
    REQUIRE(child != enc);
    enc = child;
  }
}

TEST_CASE("mutation steps are bounded") {
  roel::Rng rng(13);
  PointMassEncoding enc;
  for (int i = 0; i < 1000; ++i) {
    const auto child = enc.mutate(rng);
    CHECK(std::abs(child.box_size - enc.box_size) <= PointMassEncoding::box_size_step + 0.005);
    CHECK(std::abs(child.friction - enc.friction) <= PointMassEncoding::friction_step + 0.005);
    CHECK(std::abs(child.goal.x - enc.goal.x) <= PointMassEncoding::goal_centre_step + 0.005);
    CHECK(std::abs(child.goal.radius - enc.goal.radius) <= PointMassEncoding::goal_radius_step + 0.005);
    CHECK(std::abs(static_cast<long>(child.walls.size()) - static_cast<long>(enc.walls.size())) <= 1);
    for (const auto& wall : child.walls) CHECK(wall.to - wall.from <= 2.0);
    enc = child;
  }
}

TEST_CASE("mutation grows walls over generations") {
  roel::Rng rng(14);
  PointMassEncoding enc;
  std::size_t most = 0;
  for (int i = 0; i < 300; ++i) {
    enc = enc.mutate(rng);
    most = std::max(most, enc.walls.size());
  }
  CHECK(most >= 3);
}

TEST_CASE("mutation is deterministic given the rng stream") {
  roel::Rng a(21), b(21);
  PointMassEncoding enc;
  for (int i = 0; i < 50; ++i) {
    const auto ca = enc.mutate(a), cb = enc.mutate(b);
    REQUIRE(ca == cb);
    enc = ca;
  }
}

TEST_CASE("JSON round-trip preserves the encoding exactly") {
  roel::Rng rng(31);
  PointMassEncoding enc;
  for (int i = 0; i < 100; ++i) {
    enc = enc.mutate(rng);
    REQUIRE(PointMassEncoding::from_json(enc.to_json()) == enc);
  }
  enc.goal.x = 0.1 + 0.2;  // off-grid values survive too
  CHECK(PointMassEncoding::from_json(enc.to_json()) == enc);
}

TEST_CASE("an encoding equal to its -0 twin has the same name and JSON") {
  const auto zero = PointMassEncoding::from_json(
      R"({"box_size": 2, "friction": 0, "goal": {"x": 0, "y": 0.5, "radius": 0.1},
          "walls": [{"orientation": "vertical", "position": 0, "from": -0.5, "to": 0}]})");
  const auto negative_zero = PointMassEncoding::from_json(
      R"({"box_size": 2, "friction": -0.0, "goal": {"x": -0.0, "y": 0.5, "radius": 0.1},
          "walls": [{"orientation": "vertical", "position": -0.0, "from": -0.5, "to": -0.0}]})");
  REQUIRE(zero == negative_zero);
  CHECK(negative_zero.name() == zero.name());
  CHECK(negative_zero.to_json() == zero.to_json());
  // Mutation rounds to the 0.01 grid, where -0.004 becomes -0: built in code, the same holds.
  PointMassEncoding built = zero;
  built.goal.x = PointMassEncoding::quantize(-0.004);
  REQUIRE(std::signbit(built.goal.x));
  CHECK(built.name() == zero.name());
}

TEST_CASE("from_json refuses an out-of-range value naming the key, value and range") {
  PointMassEncoding enc;
  auto json = nlohmann::json::parse(enc.to_json());
  json["friction"] = 1.5;
  const auto message = error_message([&] { PointMassEncoding::from_json(json.dump()); });
  CHECK(message.find("'friction'") != std::string::npos);
  CHECK(message.find("1.5") != std::string::npos);
  CHECK(message.find("[0, 0.9]") != std::string::npos);
}

TEST_CASE("from_json refuses a wall whose end is not above its start") {
  PointMassEncoding enc;
  enc.walls = {vertical(0.0, -0.2, 0.4)};
  auto json = nlohmann::json::parse(enc.to_json());
  json["walls"][0]["to"] = -0.5;
  CHECK(error_message([&] { PointMassEncoding::from_json(json.dump()); }).find("walls[0].to") != std::string::npos);
}

TEST_CASE("from_json refuses unknown keys") {
  auto json = nlohmann::json::parse(PointMassEncoding{}.to_json());
  json["goal"]["radious"] = 0.2;
  CHECK(error_message([&] { PointMassEncoding::from_json(json.dump()); }).find("goal.radious") != std::string::npos);
}

TEST_CASE("from_json refuses missing keys, wrong types and malformed text") {
  auto json = nlohmann::json::parse(PointMassEncoding{}.to_json());
  json.erase("box_size");
  CHECK(error_message([&] { PointMassEncoding::from_json(json.dump()); }).find("box_size") != std::string::npos);
  json = nlohmann::json::parse(PointMassEncoding{}.to_json());
  json["walls"] = nlohmann::json::array({{{"orientation", "diagonal"}, {"position", 0}, {"from", 0}, {"to", 1}}});
  CHECK(error_message([&] { PointMassEncoding::from_json(json.dump()); }).find("orientation") != std::string::npos);
  // A wrong type in an otherwise whole encoding (the text {"box_size": "big"} alone was refused
  // for its missing 'friction', so it never reached the type).
  json = nlohmann::json::parse(PointMassEncoding{}.to_json());
  json["box_size"] = "big";
  CHECK_THROWS_WITH_AS(PointMassEncoding::from_json(json.dump()), doctest::Contains("'box_size'"), roel::Error);
  CHECK_THROWS_WITH_AS(PointMassEncoding::from_json("{not json"), doctest::Contains("JSON"), roel::Error);
}

TEST_CASE("the constructor refuses an invalid encoding such as NaN") {
  PointMassEncoding enc;
  enc.goal.radius = std::numeric_limits<double>::quiet_NaN();
  CHECK(error_message([&] { PointMass env(enc, 0); }).find("goal.radius") != std::string::npos);
}

TEST_CASE("the constructor refuses invalid options") {
  CHECK_THROWS_WITH_AS(PointMass(PointMassEncoding{}, 0, {.episode_steps = 0}),
                       doctest::Contains("key 'episode_steps' = 0"), roel::Error);
  CHECK_THROWS_WITH_AS(PointMass(PointMassEncoding{}, 0, {.max_step_distance = -1.0}),
                       doctest::Contains("key 'max_step_distance' = -1"), roel::Error);
}

TEST_CASE("name is stable for equal encodings and differs for different ones") {
  roel::Rng rng(41);
  PointMassEncoding enc;
  std::set<std::string> names;
  for (int i = 0; i < 200; ++i) {
    enc = enc.mutate(rng);
    CHECK(PointMassEncoding::from_json(enc.to_json()).name() == enc.name());
    names.insert(enc.name());
  }
  CHECK(names.size() >= 195);  // a chain can revisit an encoding, rarely
  PointMassEncoding a, b;
  a.walls = {vertical(0.0, -0.5, 0.5)};
  b.walls = {vertical(0.0, -0.5, 0.6)};  // same summary fields, different wall
  CHECK(a.name() != b.name());
  CHECK(PointMassEncoding{}.name().starts_with("pm_b2.00_f0.00_g+0.60+0.60r0.15_w0_"));
}

TEST_CASE("distance is zero for equal encodings, symmetric, and grows with differences") {
  PointMassEncoding a, b, c;
  b.friction = 0.3;
  c.friction = 0.6;
  CHECK(distance(a, a) == 0.0);
  CHECK(distance(a, b) == doctest::Approx(0.3));
  CHECK(distance(a, b) == distance(b, a));
  CHECK(distance(a, c) > distance(a, b));
  PointMassEncoding walled = a;
  walled.walls = {vertical(0.0, -0.5, 0.5)};
  CHECK(distance(a, walled) == doctest::Approx(std::sqrt(1.0 + 1.0)));
}
