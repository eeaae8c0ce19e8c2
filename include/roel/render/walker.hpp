#pragma once
/// Drawing BipedalWalker episodes — the pictures of skills people look at (paper figures 1
/// and 2): terrain with its obstacles, hull and legs in the skill's color, lidar rays.
///
/// The terrain is drawn from the walker's `Terrain` (so the ground can be filled below its
/// surface, as gym draws it); hull and legs from their Box2D bodies through `append_body`, so
/// the picture shows exactly the simulated fixtures.
#include <algorithm>
#include <span>

#include "roel/envs/bipedal_walker.hpp"
#include "roel/render/box2d.hpp"
#include "roel/render/scene.hpp"

namespace roel::render {

/// Colors of a walker picture. Defaults follow gym's renderer (green ground, white obstacles
/// with grey outlines, sky); the walker's own colors come from its skill.
struct WalkerPalette {
  Color sky = Color::rgb(0xe6, 0xef, 0xfa);
  Color ground = Color::rgb(0x66, 0x99, 0x4c);
  Color ground_line = Color::rgb(0x3d, 0x5c, 0x2e);
  Color obstacle = Color::rgb(0xff, 0xff, 0xff);
  Color obstacle_line = Color::rgb(0x99, 0x99, 0x99);
  Color lidar = Color::rgb(0xff, 0x00, 0x00, 0.5f);
  Color finish = Color::rgb(0xe6, 0x33, 0x33);
};

/// A window that follows the walker: `width_meters` wide (gym's 600 px at 30 px/m = 20 m by
/// default; less zooms in), the aspect of `width_px × height_px`, the hull a fifth of the way
/// from the left as in gym, and the ground's mean height over the window a third of the way up
/// — a mean, so the camera glides over pits and stumps instead of jumping.
inline Viewport walker_viewport(const envs::BipedalWalker& walker, int width_px = 600, int height_px = 400,
                                double width_meters = envs::walker::viewport_w_pixels / envs::walker::scale) {
  const double w = width_meters, h = width_meters * height_px / std::max(width_px, 1);
  const double x = walker.hull_position().x - w / 5;
  double sum = 0.0;
  int count = 0;
  for (const auto& p : walker.ground())
    if (p.x >= x && p.x <= x + w) {
      sum += p.y;
      ++count;
    }
  const double ground = count > 0 ? sum / count : envs::walker::terrain_height;
  const double y = ground - h / 3;
  Viewport viewport{{x, y, x + w, y + h}, width_px, height_px};
  viewport.validate();
  return viewport;
}

/// A window showing the whole course (start to finish line) in one image.
inline Viewport walker_course_viewport(const envs::Terrain& terrain, int width_px = 1600, int height_px = 200) {
  double y_max = envs::walker::terrain_height * 2;
  for (const auto& p : terrain.ground) y_max = std::max(y_max, p.y + 2 * envs::walker::leg_h + 1.0);
  for (const auto& polygon : terrain.polygons)
    for (const auto& v : polygon.vertices) y_max = std::max(y_max, v.y + 1.0);
  const double x_max = terrain.ground.empty() ? envs::walker::finish_x : terrain.ground.back().x;
  Viewport viewport{{0.0, 0.0, x_max, y_max}, width_px, height_px};
  viewport.validate();
  return viewport;
}

/// Appends the terrain: the ground filled down to y = 0 below its surface line, the obstacle
/// polygons (pit walls, stumps, stairs), and the finish line.
inline void append_walker_terrain(Frame& frame, const envs::Terrain& terrain, const WalkerPalette& palette = {}) {
  if (!terrain.ground.empty()) {
    Polygon fill{{}, palette.ground};
    Polyline line{{}, palette.ground_line, 1.5f};
    // Well below the lowest point, so no window that shows the ground shows under it.
    const double lowest =
        std::min_element(terrain.ground.begin(), terrain.ground.end(), [](const auto& a, const auto& b) {
          return a.y < b.y;
        })->y;
    const double bottom = std::min(0.0, lowest) - 20.0;
    fill.points.push_back({terrain.ground.front().x, bottom});
    for (const auto& p : terrain.ground) {
      fill.points.push_back({p.x, p.y});
      line.points.push_back({p.x, p.y});
    }
    fill.points.push_back({terrain.ground.back().x, bottom});
    frame.shapes.push_back(std::move(fill));
    frame.shapes.push_back(std::move(line));
  }
  for (const auto& polygon : terrain.polygons) {
    Polygon out{{}, palette.obstacle, palette.obstacle_line, 1.5f};
    for (const auto& v : polygon.vertices) out.points.push_back({v.x, v.y});
    frame.shapes.push_back(std::move(out));
  }
  const double finish_y =
      terrain.ground.empty() ? envs::walker::terrain_height : terrain.ground_height(envs::walker::finish_x);
  frame.shapes.push_back(Segment{{envs::walker::finish_x, finish_y},
                                 {envs::walker::finish_x, finish_y + 50 / envs::walker::scale},
                                 palette.finish,
                                 2.0f});
}

/// Appends the walker: lidar rays (to their hit points) under the body, then the legs — the
/// far pair (leg 1) darker and the near pair (leg 2) lighter than the hull, for depth — and
/// the hull in `skill` on top (gym also draws the hull last).
inline void append_walker(Frame& frame, const envs::BipedalWalker& walker, Color skill, bool lidar = true,
                          const WalkerPalette& palette = {}) {
  if (lidar)
    for (const auto& ray : walker.lidar())
      frame.shapes.push_back(Segment{to_point(ray.start), to_point(ray.point), palette.lidar, 1.0f});
  const Color far = skill.darker(0.7f);
  const Color near{skill.r + (1 - skill.r) * 0.35f, skill.g + (1 - skill.g) * 0.35f, skill.b + (1 - skill.b) * 0.35f,
                   skill.a};
  append_body(frame, walker.leg(0), far, far.darker(), 1.0f);
  append_body(frame, walker.leg(1), far, far.darker(), 1.0f);
  append_body(frame, walker.leg(2), near, skill.darker(0.5f), 1.0f);
  append_body(frame, walker.leg(3), near, skill.darker(0.5f), 1.0f);
  append_body(frame, walker.hull(), skill, skill.darker(0.5f), 1.5f);
}

/// One frame of an episode as gym shows it: a window following the walker, sky, terrain,
/// walker in the skill's color and its lidar.
inline Frame walker_frame(const envs::BipedalWalker& walker, Color skill, int width_px = 600, int height_px = 400,
                          double width_meters = envs::walker::viewport_w_pixels / envs::walker::scale,
                          bool lidar = true, const WalkerPalette& palette = {}) {
  Frame frame;
  frame.viewport = walker_viewport(walker, width_px, height_px, width_meters);
  frame.background = palette.sky;
  append_walker_terrain(frame, walker.terrain(), palette);
  append_walker(frame, walker, skill, lidar, palette);
  return frame;
}

}  // namespace roel::render
