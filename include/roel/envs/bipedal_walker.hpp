#pragma once
/// roel::envs::BipedalWalker — gym's BipedalWalker-v3 on Box2D 2.4, on POET's parametrized terrain.
///
/// A port of gym's bipedal_walker.py as POET runs it (bipedal_walker_custom.py): the same
/// constants, fixtures, filters, joints, 24-d observation, lidar, reward shaping, torque cost,
/// −100 on a fall, termination at the far end, and a time limit (2000 steps by default, POET's
/// cap) reported as truncation. The terrain comes from a `TerrainEncoding` and a terrain seed,
/// generated once and rebuilt into a fresh b2World on every reset (gym's reused world made equal
/// seeds give different rewards, gym issue 2390). The same encoding, seed, reset stream and
/// actions give bit-identical trajectories. Where Box2D 2.4 forces a difference from gym
/// (which runs Box2D 2.3 through pybox2d) is written down in docs/walker_fidelity.md.
///
/// Step throughput matters (POET runs millions of steps), so a step allocates nothing: the
/// contact listener lives in the walker, and the lidar casts its rays directly against the
/// terrain's shapes (the fixtures with category bit 1, which is all gym's lidar sees) with the
/// same Box2D shape routines the world's ray cast uses, in x order, instead of walking the
/// world's broad-phase tree that also holds the walker's own fixtures.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <box2d/box2d.h>
#include <Eigen/Core>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/envs/terrain_encoding.hpp"
#include "roel/envs/terrain_generation.hpp"

namespace roel::envs {

/// Episode settings. Defaults are POET's; `start_x_meters` is a hook for tests and
/// demonstrations that start the walker elsewhere on the course (its hull is then placed
/// 2·LEG_H above the ground under it, which is gym's placement over the start pad).
struct BipedalWalkerOptions {
  int episode_steps = 2000;  ///< time limit: the step that reaches it is truncated
  std::optional<double> start_x_meters;

  void validate(const Terrain& terrain) const {
    if (episode_steps < 1)
      throw Error::invalid("BipedalWalkerOptions", "episode_steps", episode_steps, "an integer >= 1");
    if (start_x_meters) {
      const double x = *start_x_meters;
      if (!(std::isfinite(x) && x >= terrain.ground.front().x && x <= terrain.ground.back().x))
        throw Error::invalid("BipedalWalkerOptions", "start_x_meters", x,
                             "a position on the terrain, in [" + std::to_string(terrain.ground.front().x) + ", " +
                                 std::to_string(terrain.ground.back().x) + "]");
    }
  }
};

/// Gym's BipedalWalker-v3 with POET's terrain encoding. Models `roel::EvolvableEnvironment`.
///
/// Observation (24 floats): [0] hull angle, [1] 2·ω/FPS, [2] 0.3·vx·(VIEWPORT_W/SCALE)/FPS,
/// [3] 0.3·vy·(VIEWPORT_H/SCALE)/FPS, [4] hip 1 angle, [5] hip 1 speed / SPEED_HIP, [6] knee 1
/// angle + 1, [7] knee 1 speed / SPEED_KNEE, [8] lower leg 1 ground contact, [9..13] the same
/// for leg 2, [14..23] lidar fractions (1 = nothing within LIDAR_RANGE).
/// Action (4 floats in [−1, 1]): [hip 1, knee 1, hip 2, knee 2]; motor speed SPEED·sign(a),
/// motor torque MOTORS_TORQUE·clip(|a|, 0, 1).
class BipedalWalker {
 public:
  using Encoding = TerrainEncoding;
  static constexpr int observation_dim = 24;
  static constexpr int action_dim = 4;
  static constexpr int lidar_rays = 10;
  using Observation = Eigen::Matrix<float, observation_dim, 1>;

  /// Gymnasium's observation bounds: angles ±π, speeds ±5, contacts [0, 5], lidar ±1.
  static constexpr std::array<float, observation_dim> observation_high{
      3.14159265f, 5.f, 5.f, 5.f, 3.14159265f, 5.f, 3.14159265f, 5.f, 5.f, 3.14159265f, 5.f, 3.14159265f,
      5.f,         5.f, 1.f, 1.f, 1.f,         1.f, 1.f,         1.f, 1.f, 1.f,         1.f, 1.f};
  static constexpr std::array<float, observation_dim> observation_low{
      -3.14159265f, -5.f, -5.f, -5.f, -3.14159265f, -5.f, -3.14159265f, -5.f, 0.f,  -3.14159265f, -5.f, -3.14159265f,
      -5.f,         0.f,  -1.f, -1.f, -1.f,         -1.f, -1.f,         -1.f, -1.f, -1.f,         -1.f, -1.f};

  using Options = BipedalWalkerOptions;

  /// One lidar ray of the last step, for rendering: from the hull to `end` (full range);
  /// `point` is the nearest terrain hit, or `end` when nothing is hit (fraction 1).
  struct LidarRay {
    b2Vec2 start{0.0f, 0.0f};
    b2Vec2 end{0.0f, 0.0f};
    b2Vec2 point{0.0f, 0.0f};
    float fraction = 1.0f;
  };

  /// The walker on POET's terrain for (encoding, terrain_seed).
  BipedalWalker(const TerrainEncoding& encoding, std::uint64_t terrain_seed, Options options = {})
      : BipedalWalker(generate_terrain(encoding, terrain_seed), std::move(options)) {}

  /// The walker on a given terrain (e.g. one built by hand with an obstacle at a known place).
  explicit BipedalWalker(Terrain terrain, Options options = {})
      : terrain_(std::move(terrain)), options_(std::move(options)), physics_(std::make_unique<Physics>()) {
    terrain_.validate();
    options_.validate(terrain_);
    build_terrain_shapes();
    observation_.setZero();
  }

  BipedalWalker(BipedalWalker&&) noexcept = default;
  BipedalWalker& operator=(BipedalWalker&&) noexcept = default;
  BipedalWalker(const BipedalWalker&) = delete;
  /// A fresh walker on the same terrain (the Box2D world cannot be copied): what collection over
  /// several environment copies steps besides this one.
  BipedalWalker replica() const { return BipedalWalker(terrain_, options_); }
  BipedalWalker& operator=(const BipedalWalker&) = delete;
  ~BipedalWalker() = default;

  /// Starts an episode: a new b2World with the terrain, hull and legs as gym builds them, the
  /// hull pushed by (U(−INITIAL_RANDOM, INITIAL_RANDOM), 0) drawn from `rng`, then one step
  /// with zero action whose observation is the first one (its reward is dropped, its shaping is
  /// the baseline of the first reward).
  void reset(Rng& rng) {
    using namespace walker;
    Physics& p = *physics_;
    p.world.reset();
    p.world.emplace(b2Vec2(0.0f, -10.0f));
    b2World& world = *p.world;
    p.contacts = ContactDetector{};
    world.SetContactListener(&p.contacts);

    // Terrain first, in gym's creation order: obstacle polygons as generated, then the edges.
    // One static body per piece, as gym does (body and proxy order shape Box2D's solve order).
    const auto add_static = [&](const b2Shape& shape) {
      b2BodyDef body_def;
      b2Body* body = world.CreateBody(&body_def);
      b2FixtureDef fixture;
      fixture.shape = &shape;
      fixture.friction = static_cast<float>(friction);
      fixture.filter.categoryBits = 0x0001;  // b2FixtureDef's default; gym sets it on the edges
      body->CreateFixture(&fixture);
    };
    for (const b2PolygonShape& shape : shapes_.polygons) add_static(shape);
    for (const b2EdgeShape& shape : shapes_.edges) add_static(shape);

    double init_x = terrain_step * terrain_startpad / 2;
    double init_y = terrain_height + 2 * leg_h;
    if (options_.start_x_meters) {
      init_x = *options_.start_x_meters;
      init_y = terrain_.ground_height(init_x) + 2 * leg_h;
    }

    b2PolygonShape hull_shape;
    {
      std::array<b2Vec2, hull_poly_pixels.size()> vertices;
      for (std::size_t k = 0; k < vertices.size(); ++k)
        vertices[k].Set(static_cast<float>(hull_poly_pixels[k][0] / scale),
                        static_cast<float>(hull_poly_pixels[k][1] / scale));
      hull_shape.Set(vertices.data(), static_cast<int>(vertices.size()));
    }
    b2PolygonShape leg_shape;
    leg_shape.SetAsBox(static_cast<float>(leg_w / 2), static_cast<float>(leg_h / 2));
    b2PolygonShape lower_shape;
    lower_shape.SetAsBox(static_cast<float>(0.8 * leg_w / 2), static_cast<float>(leg_h / 2));

    // Gym never lets these bodies sleep: Box2D 2.3's SetMotorSpeed wakes both bodies on every
    // step. Box2D 2.4 wakes them only when the value changes, so sleeping is disabled instead.
    b2BodyDef hull_def;
    hull_def.type = b2_dynamicBody;
    hull_def.position.Set(static_cast<float>(init_x), static_cast<float>(init_y));
    hull_def.allowSleep = false;
    p.hull = world.CreateBody(&hull_def);
    b2FixtureDef hull_fixture;
    hull_fixture.shape = &hull_shape;
    hull_fixture.density = 5.0f;
    hull_fixture.friction = 0.1f;
    hull_fixture.restitution = 0.0f;
    hull_fixture.filter.categoryBits = 0x0020;
    hull_fixture.filter.maskBits = 0x0001;
    p.hull->CreateFixture(&hull_fixture);
    p.hull->ApplyForceToCenter(b2Vec2(static_cast<float>(rng.uniform(-initial_random, initial_random)), 0.0f), true);

    const auto leg_fixture = [](const b2PolygonShape& shape) {
      b2FixtureDef fixture;
      fixture.shape = &shape;
      fixture.density = 1.0f;
      fixture.restitution = 0.0f;
      fixture.filter.categoryBits = 0x0020;
      fixture.filter.maskBits = 0x0001;
      return fixture;
    };
    const b2FixtureDef upper_fixture = leg_fixture(leg_shape);
    const b2FixtureDef lower_fixture = leg_fixture(lower_shape);

    int k = 0;
    for (int side : {-1, +1}) {
      b2BodyDef upper_def;
      upper_def.type = b2_dynamicBody;
      // Gym's sign of LEG_DOWN here is "wrong" (the hip anchor is LEG_DOWN below the hull, the
      // leg is placed LEG_DOWN above it); kept: the joint pulls the anchors together.
      upper_def.position.Set(static_cast<float>(init_x), static_cast<float>(init_y - leg_h / 2 - leg_down));
      upper_def.angle = static_cast<float>(side * 0.05);
      upper_def.allowSleep = false;
      b2Body* upper = world.CreateBody(&upper_def);
      upper->CreateFixture(&upper_fixture);

      b2RevoluteJointDef hip;
      hip.bodyA = p.hull;
      hip.bodyB = upper;
      hip.localAnchorA.Set(0.0f, static_cast<float>(leg_down));
      hip.localAnchorB.Set(0.0f, static_cast<float>(leg_h / 2));
      hip.referenceAngle = upper->GetAngle() - p.hull->GetAngle();  // pybox2d's default
      hip.enableMotor = true;
      hip.enableLimit = true;
      hip.maxMotorTorque = static_cast<float>(motors_torque);
      hip.motorSpeed = static_cast<float>(side);
      hip.lowerAngle = -0.8f;
      hip.upperAngle = 1.1f;
      p.legs[k] = upper;
      p.joints[k] = static_cast<b2RevoluteJoint*>(world.CreateJoint(&hip));
      ++k;

      b2BodyDef lower_def;
      lower_def.type = b2_dynamicBody;
      lower_def.position.Set(static_cast<float>(init_x), static_cast<float>(init_y - leg_h * 3 / 2 - leg_down));
      lower_def.angle = static_cast<float>(side * 0.05);
      lower_def.allowSleep = false;
      b2Body* lower = world.CreateBody(&lower_def);
      lower->CreateFixture(&lower_fixture);

      b2RevoluteJointDef knee;
      knee.bodyA = upper;
      knee.bodyB = lower;
      knee.localAnchorA.Set(0.0f, static_cast<float>(-leg_h / 2));
      knee.localAnchorB.Set(0.0f, static_cast<float>(leg_h / 2));
      knee.referenceAngle = lower->GetAngle() - upper->GetAngle();
      knee.enableMotor = true;
      knee.enableLimit = true;
      knee.maxMotorTorque = static_cast<float>(motors_torque);
      knee.motorSpeed = 1.0f;
      knee.lowerAngle = -1.6f;
      knee.upperAngle = -0.1f;
      p.legs[k] = lower;
      p.joints[k] = static_cast<b2RevoluteJoint*>(world.CreateJoint(&knee));
      ++k;
    }
    p.contacts.hull = p.hull;
    p.contacts.lower_legs = {p.legs[1], p.legs[3]};

    has_prev_shaping_ = false;
    episode_step_ = 0;
    const std::array<float, action_dim> zero{};
    advance(zero);  // gym's reset returns the observation of one zero-action step
  }

  /// One control step (1/FPS s): set the motors from `action`, step the world (180 velocity and
  /// 60 position iterations), cast the lidar, observe, reward. Throws `roel::Error` on a wrong
  /// size or a non-finite action, or before the first reset.
  StepResult step(ConstVectorRef action) {
    if (!physics_->world) throw Error("BipedalWalker::step: call reset() first");
    if (action.size() != action_dim)
      throw Error::invalid("BipedalWalker::step", "action.size()", action.size(), "4 (hip 1, knee 1, hip 2, knee 2)");
    std::array<float, action_dim> a;
    for (int k = 0; k < action_dim; ++k) {
      a[static_cast<std::size_t>(k)] = action[k];
      if (!std::isfinite(action[k]))
        throw Error::invalid("BipedalWalker::step", "action[" + std::to_string(k) + "]", action[k],
                             "a finite number in [-1, 1]");
    }
    StepResult result = advance(a);
    ++episode_step_;
    result.truncated = !result.terminated && episode_step_ >= options_.episode_steps;
    return result;
  }

  const Observation& observation() const noexcept { return observation_; }
  const TerrainEncoding& encoding() const noexcept { return terrain_.encoding; }
  const Terrain& terrain() const noexcept { return terrain_; }
  const Options& options() const noexcept { return options_; }
  /// Steps taken since the last reset (the reset's own zero-action step not counted).
  int episode_step() const noexcept { return episode_step_; }
  /// The hull touched the ground (gym's game_over).
  bool game_over() const noexcept { return physics_->contacts.game_over; }
  /// Lower leg `leg` (0 or 1) touches the terrain, as the observation reports it.
  bool ground_contact(int leg) const noexcept {
    return physics_->contacts.ground_contact[static_cast<std::size_t>(leg & 1)];
  }

  // What a renderer needs. Valid after the first reset.
  const b2World& world() const {
    if (!physics_->world) throw Error("BipedalWalker::world: call reset() first");
    return *physics_->world;
  }
  const b2Body& hull() const { return *checked(physics_->hull); }
  /// Legs in gym's order: [upper 1, lower 1, upper 2, lower 2].
  const b2Body& leg(int index) const { return *checked(physics_->legs.at(static_cast<std::size_t>(index))); }
  /// Joints in gym's order: [hip 1, knee 1, hip 2, knee 2].
  const b2RevoluteJoint& joint(int index) const {
    return *checked(physics_->joints.at(static_cast<std::size_t>(index)));
  }
  b2Vec2 hull_position() const { return hull().GetPosition(); }
  /// Where the walker is along the course (the hull's x, meters): what "how far a skill
  /// travels" is measured in.
  double course_position() const { return hull().GetPosition().x; }
  /// Where the first obstacle of this terrain starts (meters), or +∞ on a terrain without one.
  double first_obstacle_position() const {
    if (terrain_.placements.empty()) return std::numeric_limits<double>::infinity();
    return terrain_.ground.at(static_cast<std::size_t>(terrain_.placements.front().ground_index)).x;
  }
  const std::array<LidarRay, lidar_rays>& lidar() const noexcept { return lidar_; }
  /// The ground polyline (TERRAIN_LENGTH points), meters.
  const std::vector<TerrainPoint>& ground() const noexcept { return terrain_.ground; }
  /// The obstacle polygons (pit walls, stumps, stairs), meters.
  const std::vector<TerrainPolygon>& terrain_polygons() const noexcept { return terrain_.polygons; }

 private:
  /// Gym's ContactDetector: a contact that begins with the hull ends the episode; the lower
  /// legs set their ground flag when a contact begins and clear it when one ends (a flag, not a
  /// count, as in gym).
  struct ContactDetector final : b2ContactListener {
    b2Body* hull = nullptr;
    std::array<b2Body*, 2> lower_legs{nullptr, nullptr};
    bool game_over = false;
    std::array<bool, 2> ground_contact{false, false};

    void BeginContact(b2Contact* contact) override {
      const b2Body* a = contact->GetFixtureA()->GetBody();
      const b2Body* b = contact->GetFixtureB()->GetBody();
      if (a == hull || b == hull) game_over = true;
      for (std::size_t k = 0; k < 2; ++k)
        if (a == lower_legs[k] || b == lower_legs[k]) ground_contact[k] = true;
    }
    void EndContact(b2Contact* contact) override {
      const b2Body* a = contact->GetFixtureA()->GetBody();
      const b2Body* b = contact->GetFixtureB()->GetBody();
      for (std::size_t k = 0; k < 2; ++k)
        if (a == lower_legs[k] || b == lower_legs[k]) ground_contact[k] = false;
    }
  };

  /// The Box2D state, on the heap so the world's pointer to the listener stays valid when the
  /// walker is moved.
  struct Physics {
    std::optional<b2World> world;
    ContactDetector contacts;
    b2Body* hull = nullptr;
    std::array<b2Body*, 4> legs{};
    std::array<b2RevoluteJoint*, 4> joints{};
    ~Physics() {
      if (world) world->SetContactListener(nullptr);  // no callbacks while tearing down
    }
  };

  /// The terrain as Box2D shapes, built once: the fixtures of every reset are made from these,
  /// and the lidar casts against them.
  struct TerrainShapes {
    std::vector<b2PolygonShape> polygons;
    std::vector<b2AABB> polygon_boxes;
    std::vector<b2EdgeShape> edges;
    std::vector<float> ground_x;          ///< x of each ground point, as Box2D has it
    std::vector<int> candidate_polygons;  ///< per-step scratch, reserved once
  };

  template <class T>
  static T* checked(T* pointer) {
    if (pointer == nullptr) throw Error("BipedalWalker: call reset() first");
    return pointer;
  }

  void build_terrain_shapes() {
    shapes_.polygons.reserve(terrain_.polygons.size());
    for (const TerrainPolygon& polygon : terrain_.polygons) {
      std::array<b2Vec2, 4> v;
      for (std::size_t k = 0; k < 4; ++k)
        v[k].Set(static_cast<float>(polygon.vertices[k].x), static_cast<float>(polygon.vertices[k].y));
      b2PolygonShape shape;
      shape.Set(v.data(), 4);
      b2AABB box;
      b2Transform identity;
      identity.SetIdentity();
      shape.ComputeAABB(&box, identity, 0);
      shapes_.polygons.push_back(shape);
      shapes_.polygon_boxes.push_back(box);
    }
    const auto& g = terrain_.ground;
    shapes_.ground_x.reserve(g.size());
    for (const TerrainPoint& point : g) shapes_.ground_x.push_back(static_cast<float>(point.x));
    shapes_.edges.reserve(g.size() - 1);
    for (std::size_t k = 0; k + 1 < g.size(); ++k) {
      b2EdgeShape edge;
      edge.SetTwoSided(b2Vec2(static_cast<float>(g[k].x), static_cast<float>(g[k].y)),
                       b2Vec2(static_cast<float>(g[k + 1].x), static_cast<float>(g[k + 1].y)));
      shapes_.edges.push_back(edge);
    }
    shapes_.candidate_polygons.reserve(shapes_.polygons.size());
    for (int i = 0; i < lidar_rays; ++i) {
      const double angle = 1.5 * i / 10.0;
      ray_offset_[static_cast<std::size_t>(i)] = {std::sin(angle) * walker::lidar_range,
                                                  std::cos(angle) * walker::lidar_range};
    }
  }

  /// Gym's `_step` after the action check: motors, world step, lidar, observation, reward.
  StepResult advance(const std::array<float, action_dim>& action) {
    using namespace walker;
    Physics& p = *physics_;
    for (std::size_t k = 0; k < action_dim; ++k) {
      const float a = action[k];
      const double speed = (k % 2 == 0) ? speed_hip : speed_knee;
      const float sign = a > 0.0f ? 1.0f : (a < 0.0f ? -1.0f : 0.0f);
      p.joints[k]->SetMotorSpeed(static_cast<float>(speed) * sign);
      p.joints[k]->SetMaxMotorTorque(static_cast<float>(motors_torque) * std::min(std::abs(a), 1.0f));
    }
    p.world->Step(static_cast<float>(1.0 / fps), 6 * 30, 2 * 30);

    const b2Vec2 pos = p.hull->GetPosition();
    const b2Vec2 vel = p.hull->GetLinearVelocity();
    cast_lidar(pos);

    const double angle = p.hull->GetAngle();
    Observation& s = observation_;
    s[0] = static_cast<float>(angle);
    s[1] = static_cast<float>(2.0 * p.hull->GetAngularVelocity() / fps);
    s[2] = static_cast<float>(0.3 * vel.x * (viewport_w_pixels / scale) / fps);
    s[3] = static_cast<float>(0.3 * vel.y * (viewport_h_pixels / scale) / fps);
    for (std::size_t leg = 0; leg < 2; ++leg) {
      const b2RevoluteJoint& hip = *p.joints[2 * leg];
      const b2RevoluteJoint& knee = *p.joints[2 * leg + 1];
      const int o = 4 + 5 * static_cast<int>(leg);
      s[o + 0] = static_cast<float>(static_cast<double>(hip.GetJointAngle()));
      s[o + 1] = static_cast<float>(hip.GetJointSpeed() / speed_hip);
      s[o + 2] = static_cast<float>(knee.GetJointAngle() + 1.0);
      s[o + 3] = static_cast<float>(knee.GetJointSpeed() / speed_knee);
      s[o + 4] = p.contacts.ground_contact[leg] ? 1.0f : 0.0f;
    }
    for (int i = 0; i < lidar_rays; ++i) s[14 + i] = lidar_[static_cast<std::size_t>(i)].fraction;

    // Moving forward earns 130 per SCALE meters (~300 to the end); keeping the head straight.
    double shaping = 130 * static_cast<double>(pos.x) / scale;
    shaping -= 5.0 * std::abs(angle);
    double reward = has_prev_shaping_ ? shaping - prev_shaping_ : 0.0;
    prev_shaping_ = shaping;
    has_prev_shaping_ = true;
    for (float a : action) reward -= 0.00035 * motors_torque * std::min(std::abs(static_cast<double>(a)), 1.0);

    StepResult result;
    if (p.contacts.game_over || pos.x < 0.0f) {
      reward = -100.0;
      result.terminated = true;
    }
    if (pos.x > finish_x) result.terminated = true;  // the far end: no bonus
    result.reward = static_cast<float>(reward);
    return result;
  }

  /// Gym's lidar: ray i from the hull to (x + sin(1.5·i/10)·LIDAR_RANGE, y −
  /// cos(1.5·i/10)·LIDAR_RANGE), world frame, nearest hit among the terrain's fixtures.
  /// Each candidate shape gets Box2D's own RayCast with the ray clipped to the nearest hit so
  /// far — exactly what b2World::RayCast does with gym's callback returning the fraction — so the
  /// fractions are the world ray cast's, computed without the broad-phase walk.
  void cast_lidar(const b2Vec2 origin) {
    b2Transform identity;  // static terrain bodies sit at the origin, unrotated
    identity.SetIdentity();

    // Obstacle polygons whose box meets the box of all rays (x ∈ [x, x + R], y ∈ [y − R, y]).
    auto& candidates = shapes_.candidate_polygons;
    candidates.clear();
    const float range = static_cast<float>(walker::lidar_range);
    for (std::size_t k = 0; k < shapes_.polygon_boxes.size(); ++k) {
      const b2AABB& box = shapes_.polygon_boxes[k];
      if (box.upperBound.x >= origin.x && box.lowerBound.x <= origin.x + range &&
          box.upperBound.y >= origin.y - range && box.lowerBound.y <= origin.y)
        candidates.push_back(static_cast<int>(k));
    }

    const std::vector<float>& xs = shapes_.ground_x;
    const auto edge_count = static_cast<int>(shapes_.edges.size());
    for (int i = 0; i < lidar_rays; ++i) {
      const auto& offset = ray_offset_[static_cast<std::size_t>(i)];
      b2RayCastInput input;
      input.p1 = origin;
      input.p2.Set(static_cast<float>(static_cast<double>(origin.x) + offset[0]),
                   static_cast<float>(static_cast<double>(origin.y) - offset[1]));
      input.maxFraction = 1.0f;
      bool hit = false;
      b2RayCastOutput output;

      // Ground edges in x order, from the one under the hull; stop past the clipped ray's end.
      // The margin keeps float rounding from skipping an edge the ray touches.
      constexpr float margin = 1e-3f;
      const float x_begin = std::min(input.p1.x, input.p2.x) - margin;
      int j = static_cast<int>(std::upper_bound(xs.begin(), xs.end(), x_begin) - xs.begin()) - 1;
      if (j < 0) j = 0;
      for (; j < edge_count; ++j) {
        const float x_end = input.p1.x + input.maxFraction * (input.p2.x - input.p1.x) + margin;
        if (xs[static_cast<std::size_t>(j)] > x_end) break;
        if (shapes_.edges[static_cast<std::size_t>(j)].RayCast(&output, input, identity, 0)) {
          input.maxFraction = output.fraction;
          hit = true;
        }
      }
      for (int k : candidates) {
        if (shapes_.polygons[static_cast<std::size_t>(k)].RayCast(&output, input, identity, 0)) {
          input.maxFraction = output.fraction;
          hit = true;
        }
      }

      LidarRay& ray = lidar_[static_cast<std::size_t>(i)];
      ray.start = input.p1;
      ray.end = input.p2;
      ray.fraction = hit ? input.maxFraction : 1.0f;
      const float f = ray.fraction;
      ray.point = hit ? (1.0f - f) * input.p1 + f * input.p2 : input.p2;
    }
  }

  Terrain terrain_;
  Options options_;
  std::unique_ptr<Physics> physics_;
  TerrainShapes shapes_;
  std::array<std::array<double, 2>, lidar_rays> ray_offset_{};
  std::array<LidarRay, lidar_rays> lidar_{};
  Observation observation_;
  double prev_shaping_ = 0.0;
  bool has_prev_shaping_ = false;
  int episode_step_ = 0;
};

static_assert(EvolvableEnvironment<BipedalWalker>);

}  // namespace roel::envs
