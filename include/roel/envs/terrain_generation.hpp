#pragma once
/// Terrain generation for the BipedalWalker from a `TerrainEncoding` and a terrain seed,
/// following POET's `_generate_terrain` (bipedal_walker_custom.py), itself gym's generator with
/// the obstacle sizes drawn from the encoding's ranges.
///
/// A terrain is generated once per environment and reused on every reset (POET fixes the
/// terrain of a niche by its seed). It is plain geometry — the ground polyline and the obstacle
/// polygons, in double precision as gym computes them — so the walker, the renderer and tests
/// can all read it; the walker turns it into Box2D fixtures.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/envs/terrain_encoding.hpp"

namespace roel::envs {

/// Gym's BipedalWalker constants (bipedal_walker.py), in gym's names, in Box2D units (meters)
/// unless the name says pixels. Double precision, as Python computes them; Box2D receives them
/// rounded to float.
namespace walker {
inline constexpr double fps = 50.0;
inline constexpr double scale = 30.0;  ///< pixels per meter
inline constexpr double motors_torque = 80.0;
inline constexpr double speed_hip = 4.0;
inline constexpr double speed_knee = 6.0;
inline constexpr double lidar_range = 160.0 / scale;
inline constexpr double initial_random = 5.0;
inline constexpr double leg_down = -8.0 / scale;
inline constexpr double leg_w = 8.0 / scale;
inline constexpr double leg_h = 34.0 / scale;
inline constexpr double viewport_w_pixels = 600.0;
inline constexpr double viewport_h_pixels = 400.0;
inline constexpr double terrain_step = 14.0 / scale;
inline constexpr int terrain_length = 200;  ///< in terrain steps (ground points)
inline constexpr double terrain_height = viewport_h_pixels / scale / 4.0;
inline constexpr int terrain_grass = 10;     ///< in terrain steps
inline constexpr int terrain_startpad = 20;  ///< in terrain steps
inline constexpr double friction = 2.5;
/// HULL_POLY in pixels (divide by `scale`).
inline constexpr std::array<std::array<double, 2>, 5> hull_poly_pixels{
    {{-30.0, +9.0}, {+6.0, +9.0}, {+34.0, +1.0}, {+34.0, -8.0}, {-30.0, -8.0}}};
/// Where the episode ends: x > (TERRAIN_LENGTH − TERRAIN_GRASS) · TERRAIN_STEP.
inline constexpr double finish_x = (terrain_length - terrain_grass) * terrain_step;
/// Box2D's b2_linearSlop (5 mm): obstacle polygons thinner than this are not created, since
/// Box2D 2.4 welds their vertices and replaces a degenerate polygon by a 2×2 m box.
inline constexpr double min_obstacle_thickness = 0.005;
}  // namespace walker

/// A point of terrain geometry, meters.
struct TerrainPoint {
  double x = 0.0;
  double y = 0.0;
  friend bool operator==(const TerrainPoint&, const TerrainPoint&) = default;
};

/// The obstacle types of POET's generator (gym's states, minus grass).
enum class ObstacleKind { pit, stump, stairs };

/// One placed obstacle and the values drawn for it, in terrain steps (the units of the
/// encoding) — what tests check against the encoding's ranges and what a log can show.
struct ObstaclePlacement {
  ObstacleKind kind = ObstacleKind::pit;
  int ground_index = 0;       ///< index of the ground point where it starts
  double gap = 0.0;           ///< pit: width 1 + U(pit_gap)
  double width = 0.0;         ///< stump: randint(stump_width); stairs: randint(stair_width)
  double height = 0.0;        ///< stump: U(stump_height); stairs: U(stair_height)
  double float_height = 0.0;  ///< stump: randint(stump_float)
  int slope = 0;              ///< stairs: +1 up, −1 down
  int steps = 0;              ///< stairs: randint(stair_steps)
  friend bool operator==(const ObstaclePlacement&, const ObstaclePlacement&) = default;
};

/// A static polygon of the terrain (pit wall, stump or stair), four vertices in gym's order.
struct TerrainPolygon {
  ObstacleKind kind = ObstacleKind::pit;
  std::array<TerrainPoint, 4> vertices{};
  friend bool operator==(const TerrainPolygon&, const TerrainPolygon&) = default;
};

/// A generated terrain: the ground polyline (TERRAIN_LENGTH points, x increasing, edges between
/// consecutive points) and the obstacle polygons in creation order (the order matters to Box2D,
/// so it is gym's). Build one with `generate_terrain`, or by hand for tests.
struct Terrain {
  TerrainEncoding encoding;
  std::uint64_t seed = 0;
  std::vector<TerrainPoint> ground;
  std::vector<TerrainPolygon> polygons;
  std::vector<ObstaclePlacement> placements;

  /// Ground height under x, linear between polyline points (clamped at the ends).
  double ground_height(double x) const {
    if (ground.empty()) return walker::terrain_height;
    if (x <= ground.front().x) return ground.front().y;
    if (x >= ground.back().x) return ground.back().y;
    const auto it =
        std::upper_bound(ground.begin(), ground.end(), x, [](double v, const TerrainPoint& p) { return v < p.x; });
    const TerrainPoint& b = *it;
    const TerrainPoint& a = *(it - 1);
    if (b.x == a.x) return b.y;
    return a.y + (b.y - a.y) * (x - a.x) / (b.x - a.x);
  }

  /// Throws `roel::Error` unless the ground has at least 2 points, x increases and every
  /// number is finite — what the walker needs of a hand-built terrain.
  void validate() const {
    if (ground.size() < 2) throw Error::invalid("Terrain", "ground", ground.size(), "at least 2 points");
    for (std::size_t i = 0; i < ground.size(); ++i) {
      if (!std::isfinite(ground[i].x) || !std::isfinite(ground[i].y))
        throw Error::invalid("Terrain", "ground[" + std::to_string(i) + "]", ground[i].x, "finite coordinates");
      if (i > 0 && !(ground[i].x > ground[i - 1].x))
        throw Error::invalid("Terrain", "ground[" + std::to_string(i) + "].x", ground[i].x,
                             "x increasing along the ground (no zero-length edges)");
    }
    for (std::size_t i = 0; i < polygons.size(); ++i)
      for (const auto& v : polygons[i].vertices)
        if (!std::isfinite(v.x) || !std::isfinite(v.y))
          throw Error::invalid("Terrain", "polygons[" + std::to_string(i) + "]", v.x, "finite coordinates");
  }
};

namespace detail {
/// numpy's RandomState.randint(low, high): an integer in [low, high); [n, n] gives n.
inline double randint(Rng& rng, const TerrainRange& r) {
  const auto low = static_cast<std::int64_t>(r.low);
  const auto high = static_cast<std::int64_t>(r.high);
  if (high <= low) return static_cast<double>(low);
  return static_cast<double>(rng.integer(low, high - 1));
}
inline double sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

/// Whether Box2D can hold the polygon: every side at least b2_linearSlop long.
inline bool thick_enough(const std::array<TerrainPoint, 4>& v) {
  for (int i = 0; i < 4; ++i) {
    const TerrainPoint& a = v[static_cast<std::size_t>(i)];
    const TerrainPoint& b = v[static_cast<std::size_t>((i + 1) % 4)];
    if (std::hypot(b.x - a.x, b.y - a.y) < walker::min_obstacle_thickness) return false;
  }
  return true;
}
}  // namespace detail

/// POET's terrain generator. The random stream is (terrain_seed, Purpose::terrain), so the
/// same encoding and seed always give the same terrain, bit for bit.
///
/// The grass runs `randint(TERRAIN_GRASS/2, TERRAIN_GRASS)` = 5..9 steps; after each grass run
/// the next obstacle type is drawn uniformly among the configured ones (stumps, stairs, pits,
/// in POET's state order); every obstacle is followed by grass. The ground's y changes only on
/// grass steps (`velocity = 0.8·velocity + 0.01·sign(TERRAIN_HEIGHT − y)`, plus U(−1, 1)/SCALE
/// after the start pad, `y += roughness · velocity`), in pits (4 steps deep) and on stairs.
inline Terrain generate_terrain(const TerrainEncoding& encoding, std::uint64_t terrain_seed) {
  encoding.validate();
  using namespace walker;
  Rng rng = Rng::stream(terrain_seed, {0}, Purpose::terrain);

  Terrain terrain;
  terrain.encoding = encoding;
  terrain.seed = terrain_seed;
  terrain.ground.reserve(terrain_length);

  // POET's state numbering: grass 0, then the configured types in the order stump, stairs, pit.
  constexpr int grass = 0;
  int stump = -1, stairs = -1, pit = -1, states = 1;
  if (encoding.has_stumps()) stump = states++;
  if (encoding.has_stairs()) stairs = states++;
  if (encoding.has_pits()) pit = states++;
  const bool hardcore = states > 1;

  const auto add_polygon = [&](ObstacleKind kind, std::array<TerrainPoint, 4> vertices) {
    if (detail::thick_enough(vertices)) terrain.polygons.push_back({kind, vertices});
  };

  int state = grass;
  double velocity = 0.0;
  double y = terrain_height;
  int counter = terrain_startpad;
  bool oneshot = false;
  double pit_diff = 0.0;
  double original_y = 0.0;
  double stair_height = 0.0, stair_width = 1.0;
  int stair_slope = 1, stair_steps = 0;

  for (int i = 0; i < terrain_length; ++i) {
    const double x = i * terrain_step;
    terrain.ground.push_back({x, 0.0});

    if (state == grass && !oneshot) {
      velocity = 0.8 * velocity + 0.01 * detail::sign(terrain_height - y);
      if (i > terrain_startpad) velocity += rng.uniform(-1.0, 1.0) / scale;
      y += encoding.ground_roughness * velocity;
    } else if (state == pit && oneshot) {
      const double pit_gap = 1.0 + rng.uniform(encoding.pit_gap.low, encoding.pit_gap.high);
      const double ceiling = std::ceil(pit_gap);
      counter = static_cast<int>(ceiling);
      pit_diff = ceiling - pit_gap;
      const std::array<TerrainPoint, 4> wall{
          {{x, y}, {x + terrain_step, y}, {x + terrain_step, y - 4 * terrain_step}, {x, y - 4 * terrain_step}}};
      add_polygon(ObstacleKind::pit, wall);
      std::array<TerrainPoint, 4> far_wall = wall;
      for (auto& p : far_wall) p.x += terrain_step * pit_gap;
      add_polygon(ObstacleKind::pit, far_wall);
      ObstaclePlacement placement;
      placement.kind = ObstacleKind::pit;
      placement.ground_index = i;
      placement.gap = pit_gap;
      terrain.placements.push_back(placement);
      counter += 2;
      original_y = y;
    } else if (state == pit && !oneshot) {
      y = original_y;
      if (counter > 1) y -= 4 * terrain_step;
      if (counter == 1) {
        terrain.ground.back().x -= pit_diff * terrain_step;
        pit_diff = 0.0;
      }
    } else if (state == stump && oneshot) {
      const double stump_width = detail::randint(rng, encoding.stump_width);
      const double stump_height = rng.uniform(encoding.stump_height.low, encoding.stump_height.high);
      const double stump_float = detail::randint(rng, encoding.stump_float);
      counter = static_cast<int>(stump_width);
      const double bottom = y + stump_float * terrain_step;
      const double top = y + stump_height * terrain_step + stump_float * terrain_step;
      add_polygon(
          ObstacleKind::stump,
          {{{x, bottom}, {x + stump_width * terrain_step, bottom}, {x + stump_width * terrain_step, top}, {x, top}}});
      ObstaclePlacement placement;
      placement.kind = ObstacleKind::stump;
      placement.ground_index = i;
      placement.width = stump_width;
      placement.height = stump_height;
      placement.float_height = stump_float;
      terrain.placements.push_back(placement);
    } else if (state == stairs && oneshot) {
      stair_height = rng.uniform(encoding.stair_height.low, encoding.stair_height.high);
      stair_slope = rng.uniform() > 0.5 ? 1 : -1;
      stair_width = detail::randint(rng, encoding.stair_width);
      stair_steps = static_cast<int>(detail::randint(rng, encoding.stair_steps));
      original_y = y;
      for (int s = 0; s < stair_steps; ++s) {
        const double left = x + (s * stair_width) * terrain_step;
        const double right = x + ((1 + s) * stair_width) * terrain_step;
        const double upper = y + (s * stair_height * stair_slope) * terrain_step;
        const double lower = y + (-stair_height + s * stair_height * stair_slope) * terrain_step;
        add_polygon(ObstacleKind::stairs, {{{left, upper}, {right, upper}, {right, lower}, {left, lower}}});
      }
      counter = stair_steps * static_cast<int>(stair_width) + 1;
      ObstaclePlacement placement;
      placement.kind = ObstacleKind::stairs;
      placement.ground_index = i;
      placement.width = stair_width;
      placement.height = stair_height;
      placement.slope = stair_slope;
      placement.steps = stair_steps;
      terrain.placements.push_back(placement);
    } else if (state == stairs && !oneshot) {
      const int width = static_cast<int>(stair_width);
      const int s = stair_steps * width - counter;
      const int n = s >= 0 ? s / width : -((-s + width - 1) / width);  // Python's floor division
      y = original_y + (n * stair_height * stair_slope) * terrain_step -
          (stair_slope == -1 ? stair_height : 0.0) * terrain_step;
    }

    oneshot = false;
    terrain.ground.back().y = y;
    counter -= 1;
    if (counter == 0) {
      counter = static_cast<int>(rng.integer(terrain_grass / 2, terrain_grass - 1));
      if (state == grass && hardcore) {
        state = static_cast<int>(rng.integer(1, states - 1));
        oneshot = true;
      } else {
        state = grass;
        oneshot = true;
      }
    }
  }
  return terrain;
}

}  // namespace roel::envs
