// BipedalWalker step throughput beside the raw Box2D world step it is built on.
//
// BM_WalkerStep: roel::envs::BipedalWalker::step with uniform random actions in [-1, 1]^4, resetting
// (a new b2World each time) whenever an episode terminates or is truncated — what POET's
// rollouts do — on flat and on hardcore terrain.
// BM_RawBox2DStep: the same bodies, fixtures and 4 motorized revolute joints on the same flat
// edges, built with plain Box2D calls, driven by the same random stream, so it simulates the
// very same episodes bit for bit (same resets count): b2World::Step(1/50, 180, 60) with motor
// commands, a hull-contact listener and the end-of-episode checks — no lidar, observation or
// reward. The ratio of the two flat rates is the cost of everything the walker adds.
// BM_WalkerReset: the cost of one reset (new world, terrain bodies, walker, first step).
// Items are environment steps.
#include <benchmark/benchmark.h>

#include <array>
#include <memory>

#include <box2d/box2d.h>

#include <roel/envs/bipedal_walker.hpp>

namespace {

using roel::Rng;
using roel::envs::BipedalWalker;
using roel::envs::TerrainEncoding;

void random_action(Rng& rng, Eigen::Vector4f& action) {
  for (int k = 0; k < 4; ++k) action[k] = static_cast<float>(rng.uniform(-1.0, 1.0));
}

void BM_WalkerStep(benchmark::State& state) {
  const TerrainEncoding encoding = state.range(0) == 0 ? TerrainEncoding::flat() : TerrainEncoding::hardcore();
  BipedalWalker env(encoding, 7);
  Rng rng(11);
  env.reset(rng);
  Eigen::Vector4f action;
  std::int64_t resets = 0;
  for (auto _ : state) {
    random_action(rng, action);
    const roel::StepResult r = env.step(action);
    benchmark::DoNotOptimize(env.observation().data());
    if (r.terminated || r.truncated) {
      env.reset(rng);
      ++resets;
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["resets"] = static_cast<double>(resets);
  state.counters["steps_per_episode"] = static_cast<double>(state.iterations()) / static_cast<double>(resets + 1);
  state.SetLabel(state.range(0) == 0 ? "flat" : "hardcore");
}
// Fixed iteration counts: the walker on flat ground and the raw world then run the very same
// episodes, which the equal "resets" counters confirm.
constexpr benchmark::IterationCount steps_per_run = 100000;
BENCHMARK(BM_WalkerStep)->Arg(0)->Arg(1)->Iterations(steps_per_run)->Unit(benchmark::kMicrosecond);

/// One reset: a new b2World with the terrain (one static body per edge and polygon, as gym),
/// hull, legs and joints, plus gym's zero-action step.
void BM_WalkerReset(benchmark::State& state) {
  const TerrainEncoding encoding = state.range(0) == 0 ? TerrainEncoding::flat() : TerrainEncoding::hardcore();
  BipedalWalker env(encoding, 7);
  Rng rng(11);
  for (auto _ : state) {
    env.reset(rng);
    benchmark::DoNotOptimize(env.observation().data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(state.range(0) == 0 ? "flat" : "hardcore");
}
BENCHMARK(BM_WalkerReset)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// Gym's hull-contact rule, the only contact the raw episodes need to end like the walker's.
struct HullContact final : b2ContactListener {
  b2Body* hull = nullptr;
  bool touched = false;
  void BeginContact(b2Contact* contact) override {
    if (contact->GetFixtureA()->GetBody() == hull || contact->GetFixtureB()->GetBody() == hull) touched = true;
  }
};

/// The walker's bodies and joints, built with plain Box2D calls (gym's values), on flat edges.
struct RawWorld {
  b2World world{b2Vec2(0.0f, -10.0f)};
  HullContact contact;
  b2Body* hull = nullptr;
  std::array<b2RevoluteJoint*, 4> joints{};
  int steps = 0;

  explicit RawWorld(Rng& rng) {
    namespace w = roel::envs::walker;
    world.SetContactListener(&contact);
    for (int i = 0; i + 1 < w::terrain_length; ++i) {
      b2BodyDef def;
      b2Body* body = world.CreateBody(&def);
      b2EdgeShape edge;
      edge.SetTwoSided(b2Vec2(static_cast<float>(i * w::terrain_step), static_cast<float>(w::terrain_height)),
                       b2Vec2(static_cast<float>((i + 1) * w::terrain_step), static_cast<float>(w::terrain_height)));
      b2FixtureDef fixture;
      fixture.shape = &edge;
      fixture.friction = 2.5f;
      body->CreateFixture(&fixture);
    }
    const float x = static_cast<float>(w::terrain_step * w::terrain_startpad / 2);
    const double y = w::terrain_height + 2 * w::leg_h;
    b2Vec2 hull_vertices[5];
    for (int k = 0; k < 5; ++k)
      hull_vertices[k].Set(static_cast<float>(w::hull_poly_pixels[k][0] / w::scale),
                           static_cast<float>(w::hull_poly_pixels[k][1] / w::scale));
    b2PolygonShape hull_shape, upper_shape, lower_shape;
    hull_shape.Set(hull_vertices, 5);
    upper_shape.SetAsBox(static_cast<float>(w::leg_w / 2), static_cast<float>(w::leg_h / 2));
    lower_shape.SetAsBox(static_cast<float>(0.8 * w::leg_w / 2), static_cast<float>(w::leg_h / 2));

    b2BodyDef hull_def;
    hull_def.type = b2_dynamicBody;
    hull_def.allowSleep = false;
    hull_def.position.Set(x, static_cast<float>(y));
    hull = world.CreateBody(&hull_def);
    contact.hull = hull;
    b2FixtureDef hull_fixture;
    hull_fixture.shape = &hull_shape;
    hull_fixture.density = 5.0f;
    hull_fixture.friction = 0.1f;
    hull_fixture.filter.categoryBits = 0x20;
    hull_fixture.filter.maskBits = 0x1;
    hull->CreateFixture(&hull_fixture);
    hull->ApplyForceToCenter(b2Vec2(static_cast<float>(rng.uniform(-5.0, 5.0)), 0.0f), true);
    int k = 0;
    for (int side : {-1, 1}) {
      b2BodyDef def;
      def.type = b2_dynamicBody;
      def.allowSleep = false;
      def.angle = static_cast<float>(side * 0.05);
      def.position.Set(x, static_cast<float>(y - w::leg_h / 2 - w::leg_down));
      b2Body* upper = world.CreateBody(&def);
      b2FixtureDef leg_fixture;
      leg_fixture.density = 1.0f;
      leg_fixture.filter.categoryBits = 0x20;
      leg_fixture.filter.maskBits = 0x1;
      leg_fixture.shape = &upper_shape;
      upper->CreateFixture(&leg_fixture);
      b2RevoluteJointDef hip;
      hip.bodyA = hull;
      hip.bodyB = upper;
      hip.localAnchorA.Set(0.0f, static_cast<float>(w::leg_down));
      hip.localAnchorB.Set(0.0f, static_cast<float>(w::leg_h / 2));
      hip.referenceAngle = upper->GetAngle();
      hip.enableMotor = hip.enableLimit = true;
      hip.maxMotorTorque = 80.0f;
      hip.motorSpeed = static_cast<float>(side);
      hip.lowerAngle = -0.8f;
      hip.upperAngle = 1.1f;
      joints[k++] = static_cast<b2RevoluteJoint*>(world.CreateJoint(&hip));

      def.position.Set(x, static_cast<float>(y - w::leg_h * 3 / 2 - w::leg_down));
      b2Body* lower = world.CreateBody(&def);
      leg_fixture.shape = &lower_shape;
      lower->CreateFixture(&leg_fixture);
      b2RevoluteJointDef knee;
      knee.bodyA = upper;
      knee.bodyB = lower;
      knee.localAnchorA.Set(0.0f, static_cast<float>(-w::leg_h / 2));
      knee.localAnchorB.Set(0.0f, static_cast<float>(w::leg_h / 2));
      knee.enableMotor = knee.enableLimit = true;
      knee.maxMotorTorque = 80.0f;
      knee.motorSpeed = 1.0f;
      knee.lowerAngle = -1.6f;
      knee.upperAngle = -0.1f;
      joints[k++] = static_cast<b2RevoluteJoint*>(world.CreateJoint(&knee));
    }
    step(Eigen::Vector4f::Zero());  // as the walker's reset does
    steps = 0;
  }

  /// Returns whether the episode is over, by the walker's rules.
  bool step(const Eigen::Vector4f& action) {
    for (std::size_t k = 0; k < 4; ++k) {
      const float a = action[static_cast<Eigen::Index>(k)];
      const float speed = (k % 2 == 0) ? 4.0f : 6.0f;
      joints[k]->SetMotorSpeed(a > 0.0f ? speed : (a < 0.0f ? -speed : 0.0f));
      joints[k]->SetMaxMotorTorque(80.0f * std::min(std::abs(a), 1.0f));
    }
    world.Step(1.0f / 50.0f, 180, 60);
    ++steps;
    const float x = hull->GetPosition().x;
    return contact.touched || x < 0.0f || x > roel::envs::walker::finish_x || steps >= 2000;
  }
};

void BM_RawBox2DStep(benchmark::State& state) {
  Rng rng(11);
  auto raw = std::make_unique<RawWorld>(rng);
  Eigen::Vector4f action;
  std::int64_t resets = 0;
  for (auto _ : state) {
    random_action(rng, action);
    if (raw->step(action)) {
      raw.reset();  // the old world goes first, as in the walker
      raw = std::make_unique<RawWorld>(rng);
      ++resets;
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["resets"] = static_cast<double>(resets);
  state.counters["steps_per_episode"] = static_cast<double>(state.iterations()) / static_cast<double>(resets + 1);
  state.SetLabel("flat");
}
BENCHMARK(BM_RawBox2DStep)->Iterations(steps_per_run)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
