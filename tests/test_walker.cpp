// roel::envs::BipedalWalker: gym's BipedalWalker-v3 on Box2D 2.4 — observation layout and bounds,
// contacts, lidar, reward formula, termination and truncation, determinism, input checks.
#include <doctest/doctest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <box2d/box2d.h>

#include <roel/concepts.hpp>
#include <roel/envs/bipedal_walker.hpp>

using roel::Rng;
using roel::StepResult;
using roel::envs::BipedalWalker;
using roel::envs::Terrain;
using roel::envs::TerrainEncoding;
namespace walker = roel::envs::walker;

#include "support/count_allocations.hpp"  // so a test can check that stepping allocates nothing
#include "support/error_message.hpp"
using roel::testing::allocations;
using roel::testing::error_message;

namespace {

Eigen::Vector4f random_action(Rng& rng) {
  Eigen::Vector4f a;
  for (int k = 0; k < 4; ++k) a[k] = static_cast<float>(rng.uniform(-1.0, 1.0));
  return a;
}

/// Gym's reward shaping for the walker's current state: 130·x/SCALE − 5·|hull angle|.
double shaping(const BipedalWalker& env) {
  return 130 * static_cast<double>(env.hull_position().x) / walker::scale -
         5.0 * std::abs(static_cast<double>(env.hull().GetAngle()));
}

/// Whether a lower leg has a touching contact with any fixture right now.
bool touching(const b2Body& body) {
  for (const b2ContactEdge* edge = body.GetContactList(); edge != nullptr; edge = edge->next)
    if (edge->contact->IsTouching()) return true;
  return false;
}

/// Gym v3's lidar callback: ignore fixtures without category bit 1, clip to the nearest hit.
struct GymLidarCallback : b2RayCastCallback {
  float fraction = 1.0f;
  float ReportFixture(b2Fixture* fixture, const b2Vec2&, const b2Vec2&, float f) override {
    if ((fixture->GetFilterData().categoryBits & 1) == 0) return -1.0f;
    fraction = f;
    return f;
  }
};

/// One full trajectory (observations and rewards) of `steps` random actions after a reset.
std::vector<float> rollout(BipedalWalker& env, std::uint64_t reset_seed, std::uint64_t action_seed, int steps) {
  Rng reset_rng(reset_seed), action_rng(action_seed);
  env.reset(reset_rng);
  std::vector<float> trace(env.observation().data(), env.observation().data() + 24);
  for (int t = 0; t < steps; ++t) {
    const StepResult r = env.step(random_action(action_rng));
    trace.insert(trace.end(), env.observation().data(), env.observation().data() + 24);
    trace.push_back(r.reward);
    if (r.terminated || r.truncated) break;
  }
  return trace;
}

}  // namespace

TEST_CASE("BipedalWalker models EvolvableEnvironment with gym's sizes") {
  CHECK(roel::EvolvableEnvironment<BipedalWalker>);
  CHECK(BipedalWalker::observation_dim == 24);
  CHECK(BipedalWalker::action_dim == 4);
}

TEST_CASE("the reset observation matches gym's on flat ground") {
  // Gym's BipedalWalker-v3 reset observation (lidar, contacts, hull angle and vertical speed do
  // not depend on the random push); the lidar values are gym's to 7 digits.
  const std::array<float, 10> gym_lidar{0.440814018f, 0.445820123f, 0.461422771f, 0.489550203f, 0.534102798f,
                                        0.602461040f, 0.709148884f, 0.885931849f, 1.0f,         1.0f};
  BipedalWalker env(TerrainEncoding::normal(), 0);
  Rng rng(3);
  env.reset(rng);
  const auto& o = env.observation();
  for (int i = 0; i < 10; ++i)
    CHECK(o[14 + i] == doctest::Approx(gym_lidar[static_cast<std::size_t>(i)]).epsilon(1e-5));
  CHECK(o[8] == 1.0f);  // both lower legs start in contact (the legs are pulled into the ground)
  CHECK(o[13] == 1.0f);
  CHECK(o[0] == doctest::Approx(2.7475e-3).epsilon(1e-3));
  CHECK(o[3] == doctest::Approx(-1.6e-2).epsilon(1e-3));
  CHECK(o[6] == doctest::Approx(0.8602).epsilon(2e-3));
}

TEST_CASE("observation entries are the hull, joint, contact and lidar quantities in gym's order") {
  BipedalWalker env(TerrainEncoding::hardcore(), 4);
  Rng rng(5);
  env.reset(rng);
  for (int t = 0; t < 60; ++t) {
    env.step(random_action(rng));
    const auto& o = env.observation();
    const b2Body& hull = env.hull();
    CHECK(o[0] == static_cast<float>(hull.GetAngle()));
    CHECK(o[1] == static_cast<float>(2.0 * hull.GetAngularVelocity() / 50.0));
    CHECK(o[2] == static_cast<float>(0.3 * hull.GetLinearVelocity().x * 20.0 / 50.0));
    CHECK(o[3] == static_cast<float>(0.3 * hull.GetLinearVelocity().y * (400.0 / 30.0) / 50.0));
    for (int leg = 0; leg < 2; ++leg) {
      const int base = 4 + 5 * leg;
      CHECK(o[base + 0] == static_cast<float>(env.joint(2 * leg).GetJointAngle()));
      CHECK(o[base + 1] == static_cast<float>(env.joint(2 * leg).GetJointSpeed() / 4.0));
      CHECK(o[base + 2] == static_cast<float>(env.joint(2 * leg + 1).GetJointAngle() + 1.0));
      CHECK(o[base + 3] == static_cast<float>(env.joint(2 * leg + 1).GetJointSpeed() / 6.0));
      // Contact: the walker's flag, which Box2D's contact list of the lower leg must confirm
      // (touching without the flag: the test below).
      CHECK(o[base + 4] == (env.ground_contact(leg) ? 1.0f : 0.0f));
      if (o[base + 4] == 1.0f) CHECK(touching(env.leg(2 * leg + 1)));
    }
    // Lidar: gym's ten rays cast here from the hull, not read back from the walker.
    for (int i = 0; i < 10; ++i) {
      const b2Vec2 start = hull.GetPosition();
      const float range = 160.0f / 30.0f;
      const b2Vec2 end = start + range * b2Vec2(std::sin(1.5f * i / 10.0f), -std::cos(1.5f * i / 10.0f));
      GymLidarCallback callback;
      env.world().RayCast(&callback, start, end);
      CHECK(o[14 + i] == doctest::Approx(callback.fraction).epsilon(1e-6));
    }
  }
}

TEST_CASE("observations stay within Gymnasium's bounds under random actions") {
  BipedalWalker env(TerrainEncoding::hardcore(), 8);
  Rng rng(9);
  int steps = 0;
  for (int episode = 0; episode < 5; ++episode) {
    env.reset(rng);
    for (int t = 0; t < 400; ++t, ++steps) {
      const auto& o = env.observation();
      for (int i = 0; i < 24; ++i) {
        CHECK(o[i] >= BipedalWalker::observation_low[static_cast<std::size_t>(i)]);
        CHECK(o[i] <= BipedalWalker::observation_high[static_cast<std::size_t>(i)]);
      }
      for (int i = 14; i < 24; ++i) CHECK(o[i] > 0.0f);  // a fraction, 1 when nothing is hit
      const StepResult r = env.step(random_action(rng));
      if (r.terminated || r.truncated) break;
    }
  }
  CHECK(steps > 100);
}

TEST_CASE("a set contact flag means the lower leg touches, and a touching leg's flag is mostly set") {
  // The oracle is Box2D's contact list of each lower leg. The flag is gym's (set when a contact
  // begins, cleared when any ends), so a leg that leaves one ground polygon while still on the next
  // reads 0 until a contact begins again: "touching" implies the flag only mostly (gym's normal
  // terrain is a chain of short ground polygons, so a foot often crosses from one to the next).
  BipedalWalker env(TerrainEncoding::normal(), 2);
  Rng rng(12);
  std::array<int, 2> touching_steps{}, flagged_touching_steps{}, free_steps{};
  for (int episode = 0; episode < 4; ++episode) {
    env.reset(rng);
    for (int t = 0; t < 300; ++t) {
      const StepResult r = env.step(random_action(rng));
      for (int leg = 0; leg < 2; ++leg) {
        const bool touches = touching(env.leg(2 * leg + 1));
        if (env.ground_contact(leg)) CHECK(touches);
        touching_steps[leg] += touches;
        flagged_touching_steps[leg] += touches && env.ground_contact(leg);
        free_steps[leg] += !touches;
      }
      if (r.terminated || r.truncated) break;
    }
  }
  for (int leg = 0; leg < 2; ++leg) {
    MESSAGE("leg ", leg, ": touching ", touching_steps[leg], " steps, flag set in ", flagged_touching_steps[leg],
            ", free ", free_steps[leg]);
    CHECK(free_steps[leg] > 0);
    REQUIRE(touching_steps[leg] > 0);
    CHECK(flagged_touching_steps[leg] >= 0.75 * touching_steps[leg]);  // measured: 85% and 83%
  }
}

TEST_CASE("lidar measures the distance to a stump placed at a known position") {
  // Flat ground with one tall stump whose left face is 3 m ahead of the hull's start.
  Terrain terrain = roel::envs::generate_terrain(TerrainEncoding::flat(), 0);
  const double start_x = walker::terrain_step * walker::terrain_startpad / 2;
  const double face_x = start_x + 3.0;
  const double ground = walker::terrain_height;
  terrain.polygons.push_back(
      {roel::envs::ObstacleKind::stump,
       {{{face_x, ground}, {face_x + 1.0, ground}, {face_x + 1.0, ground + 2.2}, {face_x, ground + 2.2}}}});
  BipedalWalker env(std::move(terrain));
  Rng rng(1);
  env.reset(rng);
  // Ray 9 points 1.35 rad from straight down: it meets the face x = face_x at fraction
  // (face_x − x) / (sin(1.35)·LIDAR_RANGE), above the ground and below the stump's top.
  const b2Vec2 p = env.hull_position();
  const double range = walker::lidar_range;
  const double expected = (face_x - p.x) / (std::sin(1.35) * range);
  const double hit_y = p.y - expected * std::cos(1.35) * range;
  REQUIRE(hit_y > ground);
  REQUIRE(hit_y < ground + 2.2);
  CHECK(env.observation()[23] == doctest::Approx(expected).epsilon(1e-5));
  CHECK(env.lidar()[9].point.x == doctest::Approx(face_x).epsilon(1e-5));
  // Without the stump the same ray reaches nothing.
  BipedalWalker open(TerrainEncoding::flat(), 0);
  Rng same(1);
  open.reset(same);
  CHECK(open.observation()[23] == 1.0f);
}

TEST_CASE("lidar on flat ground reads the hull's height over the ground") {
  BipedalWalker env(TerrainEncoding::flat(), 0);
  Rng rng(2);
  env.reset(rng);
  const double height = env.hull_position().y - walker::terrain_height;
  for (int i = 0; i < 10; ++i) {
    const double angle = 1.5 * i / 10.0;
    const double expected = height / (std::cos(angle) * walker::lidar_range);
    if (expected < 1.0)
      CHECK(env.observation()[14 + i] == doctest::Approx(expected).epsilon(1e-5));
    else
      CHECK(env.observation()[14 + i] == 1.0f);
  }
}

TEST_CASE("lidar equals Box2D's world ray cast against category-1 fixtures, bit for bit") {
  // Start the walker every 2 m along a hardcore course so that the rays sweep every pit wall,
  // stump and stair, and compare each ray with b2World::RayCast and gym v3's callback.
  const Terrain terrain = roel::envs::generate_terrain(TerrainEncoding::hardcore(), 21);
  Rng rng(22);
  int compared = 0, hits = 0;
  for (double x = 2.0; x < walker::finish_x; x += 2.0) {
    BipedalWalker::Options options;
    options.start_x_meters = x;
    BipedalWalker env(terrain, options);
    env.reset(rng);
    for (int t = 0; t < 5; ++t) {
      env.step(random_action(rng));
      for (int i = 0; i < 10; ++i) {
        const auto& ray = env.lidar()[static_cast<std::size_t>(i)];
        GymLidarCallback callback;
        env.world().RayCast(&callback, ray.start, ray.end);
        CHECK(ray.fraction == callback.fraction);
        ++compared;
        hits += ray.fraction < 1.0f;
      }
    }
  }
  CHECK(compared > 1000);
  CHECK(hits > 500);
}

TEST_CASE("a zero action costs no torque: the reward is the change in shaping") {
  BipedalWalker env(TerrainEncoding::normal(), 3);
  Rng rng(4);
  env.reset(rng);
  for (int t = 0; t < 30; ++t) {
    const double before = shaping(env);
    const StepResult r = env.step(Eigen::Vector4f::Zero());
    REQUIRE_FALSE(r.terminated);
    CHECK(r.reward == doctest::Approx(shaping(env) - before).epsilon(1e-6));
  }
}

TEST_CASE("each motor costs 0.00035 * MOTORS_TORQUE * clip(|a|, 0, 1)") {
  BipedalWalker env(TerrainEncoding::normal(), 3);
  Rng rng(4);
  env.reset(rng);
  const Eigen::Vector4f action(0.5f, -1.0f, 2.0f, -0.25f);  // 2 is clipped to 1
  const double before = shaping(env);
  const StepResult r = env.step(action);
  const double cost = 0.00035 * 80.0 * (0.5 + 1.0 + 1.0 + 0.25);
  CHECK(r.reward == doctest::Approx(shaping(env) - before - cost).epsilon(1e-6));
}

TEST_CASE("a fall onto the hull gives -100 and terminates") {
  BipedalWalker env(TerrainEncoding::flat(), 0);
  Rng rng(1);
  env.reset(rng);
  StepResult r;
  int t = 0;
  for (; t < 500; ++t) {  // without torque the walker collapses onto its hull
    r = env.step(Eigen::Vector4f::Zero());
    if (r.terminated) break;
  }
  REQUIRE(r.terminated);
  CHECK(env.game_over());
  CHECK(r.reward == -100.0f);
  CHECK_FALSE(r.truncated);
  CHECK(t > 10);
}

TEST_CASE("moving behind the start line (x < 0) gives -100 and terminates") {
  // Start at x = 0 and pick a reset stream whose push is backwards.
  for (std::uint64_t seed = 0;; ++seed) {
    REQUIRE(seed < 50);
    BipedalWalker::Options options;
    options.start_x_meters = 0.0;
    BipedalWalker env(TerrainEncoding::flat(), 0, options);
    Rng rng(seed);
    env.reset(rng);
    if (env.hull_position().x >= 0.0f) continue;
    const StepResult r = env.step(Eigen::Vector4f::Zero());
    REQUIRE(env.hull_position().x < 0.0f);
    CHECK_FALSE(env.game_over());
    CHECK(r.terminated);
    CHECK(r.reward == -100.0f);
    break;
  }
}

TEST_CASE("reaching the far end terminates without a bonus") {
  BipedalWalker::Options options;
  options.start_x_meters = walker::finish_x + 0.3;
  BipedalWalker env(TerrainEncoding::flat(), 0, options);
  Rng rng(1);
  env.reset(rng);
  const double before = shaping(env);
  const StepResult r = env.step(Eigen::Vector4f::Zero());
  CHECK(r.terminated);
  CHECK_FALSE(r.truncated);
  CHECK_FALSE(env.game_over());
  CHECK(r.reward == doctest::Approx(shaping(env) - before).epsilon(1e-6));
}

TEST_CASE("the time limit truncates the episode without terminating it") {
  BipedalWalker::Options options;
  options.episode_steps = 5;
  BipedalWalker env(TerrainEncoding::normal(), 0, options);
  Rng rng(0);
  env.reset(rng);
  for (int t = 1; t <= 5; ++t) {
    const StepResult r = env.step(Eigen::Vector4f::Constant(0.2f));
    CHECK_FALSE(r.terminated);
    CHECK(r.truncated == (t == 5));
    CHECK(env.episode_step() == t);
  }
  env.reset(rng);
  CHECK(env.episode_step() == 0);
}

TEST_CASE("a step allocates no memory") {
  BipedalWalker env(TerrainEncoding::hardcore(), 3);
  Rng rng(4);
  env.reset(rng);
  std::vector<Eigen::Vector4f> actions;
  for (int t = 0; t < 500; ++t) actions.push_back(random_action(rng));
  const long probe = allocations.load();
  { const std::vector<int> counted(8); }
  REQUIRE(allocations.load() > probe);  // the counter sees allocations
  const long before = allocations.load();
  for (const auto& action : actions) env.step(action);  // past termination too: physics go on
  const long during = allocations.load() - before;
  CHECK(during == 0);
}

TEST_CASE("the default time limit is POET's 2000 steps") { CHECK(BipedalWalker::Options{}.episode_steps == 2000); }

TEST_CASE("the walker never falls asleep under a repeated action") {
  BipedalWalker env(TerrainEncoding::flat(), 0);
  Rng rng(1);
  env.reset(rng);
  for (int t = 0; t < 400; ++t) {  // collapses, then lies still with unchanged motor commands
    env.step(Eigen::Vector4f::Zero());
    CHECK(env.hull().IsAwake());
    for (int k = 0; k < 4; ++k) CHECK(env.leg(k).IsAwake());
  }
}

TEST_CASE("same encoding, seed and actions give bit-identical trajectories") {
  BipedalWalker a(TerrainEncoding::hardcore(), 5);
  BipedalWalker b(TerrainEncoding::hardcore(), 5);
  const std::vector<float> ta = rollout(a, 1, 2, 500);
  const std::vector<float> tb = rollout(b, 1, 2, 500);
  CHECK(ta.size() > 24 * 20);
  CHECK(ta == tb);
}

TEST_CASE("repeated resets replay the same episode: a new world each time") {
  BipedalWalker env(TerrainEncoding::hardcore(), 5);
  const std::vector<float> first = rollout(env, 1, 2, 300);
  rollout(env, 7, 8, 300);  // something else in between
  const std::vector<float> again = rollout(env, 1, 2, 300);
  CHECK(first == again);
}

TEST_CASE("different reset streams push the hull differently") {
  BipedalWalker env(TerrainEncoding::normal(), 5);
  Rng a(1), b(2);
  env.reset(a);
  const float vx_a = env.observation()[2];
  env.reset(b);
  CHECK(env.observation()[2] != vx_a);
}

TEST_CASE("different terrain seeds give different trajectories") {
  BipedalWalker a(TerrainEncoding::hardcore(), 5);
  BipedalWalker b(TerrainEncoding::hardcore(), 6);
  CHECK(rollout(a, 1, 2, 300) != rollout(b, 1, 2, 300));
}

TEST_CASE("every terrain piece is a fixture of the world, the walker has 5 bodies and 4 joints") {
  BipedalWalker env(TerrainEncoding::hardcore(), 9);
  Rng rng(0);
  env.reset(rng);
  const std::size_t pieces = env.terrain_polygons().size() + (env.ground().size() - 1);
  CHECK(env.world().GetBodyCount() == static_cast<int>(pieces + 5));
  CHECK(env.world().GetJointCount() == 4);
  CHECK(env.hull().GetMass() == doctest::Approx(5.4222).epsilon(1e-4));
  CHECK(env.leg(0).GetMass() == doctest::Approx(0.3022).epsilon(1e-3));
  CHECK(env.leg(1).GetMass() == doctest::Approx(0.2418).epsilon(1e-3));
  CHECK(env.hull().GetFixtureList()->GetFilterData().categoryBits == 0x0020);
  CHECK(env.hull().GetFixtureList()->GetFilterData().maskBits == 0x0001);
}

TEST_CASE("non-finite actions are refused with roel::Error") {
  BipedalWalker env(TerrainEncoding::flat(), 0);
  Rng rng(0);
  env.reset(rng);
  Eigen::Vector4f action = Eigen::Vector4f::Zero();
  action[2] = std::nanf("");
  CHECK(std::string(error_message([&] { env.step(action); })).find("action[2]") != std::string::npos);
  action[2] = INFINITY;
  CHECK_THROWS_AS(env.step(action), roel::Error);
}

TEST_CASE("an action of the wrong size is refused") {
  BipedalWalker env(TerrainEncoding::flat(), 0);
  Rng rng(0);
  env.reset(rng);
  CHECK_THROWS_AS(env.step(Eigen::Vector3f::Zero()), roel::Error);
}

TEST_CASE("stepping before the first reset is refused") {
  BipedalWalker env(TerrainEncoding::flat(), 0);
  CHECK_THROWS_AS(env.step(Eigen::Vector4f::Zero()), roel::Error);
  CHECK_THROWS_AS(env.world(), roel::Error);
}

TEST_CASE("bad options and encodings are refused with roel::Error") {
  BipedalWalker::Options zero_steps;
  zero_steps.episode_steps = 0;
  CHECK(error_message([&] { BipedalWalker(TerrainEncoding::flat(), 0, zero_steps); }).find("episode_steps") !=
        std::string::npos);
  BipedalWalker::Options off_course;
  off_course.start_x_meters = 500.0;
  CHECK_THROWS_WITH_AS(BipedalWalker(TerrainEncoding::flat(), 0, off_course), doctest::Contains("start_x_meters"),
                       roel::Error);
  TerrainEncoding bad;
  bad.ground_roughness = -1.0;
  CHECK_THROWS_WITH_AS(BipedalWalker(bad, 0), doctest::Contains("ground_roughness"), roel::Error);
}

TEST_CASE("a moved walker keeps its contact listener and keeps working") {
  BipedalWalker original(TerrainEncoding::flat(), 0);
  Rng rng(1);
  original.reset(rng);
  BipedalWalker moved(std::move(original));
  StepResult r;
  for (int t = 0; t < 500 && !r.terminated; ++t) r = moved.step(Eigen::Vector4f::Zero());
  CHECK(r.terminated);  // the fall is seen: the listener survived the move
  CHECK(moved.game_over());
}
