#pragma once
/// Drawing a PointMass environment and trajectories in it — the picture DADS papers show of
/// skills: the box, its walls and goal, and one path per rollout colored by its skill.
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "roel/core/error.hpp"
#include "roel/envs/point_mass.hpp"
#include "roel/render/scene.hpp"

namespace roel::render {

/// The box [−h, h]² plus `margin` (fraction of the box) on each side, in a square image.
inline Viewport point_mass_viewport(const envs::PointMassEncoding& encoding, int size_px = 480, double margin = 0.04) {
  const double h = encoding.box_size / 2 * (1 + 2 * margin);
  Viewport viewport{{-h, -h, h, h}, size_px, size_px};
  viewport.validate();
  return viewport;
}

/// Appends the environment itself: box floor and outline, the goal disc, then the walls
/// (drawn last of the three so they stay visible over the goal).
inline void append_point_mass(Frame& frame, const envs::PointMassEncoding& encoding) {
  const double h = encoding.box_size / 2;
  frame.shapes.push_back(
      Polygon{{{-h, -h}, {h, -h}, {h, h}, {-h, h}}, Color::rgb(0xf7, 0xf7, 0xf2), Color::rgb(0x33, 0x33, 0x33), 2.0f});
  frame.shapes.push_back(Circle{{encoding.goal.x * h, encoding.goal.y * h},
                                encoding.goal.radius * h,
                                Color::rgb(0x2c, 0xa0, 0x2c, 0.25f),
                                Color::rgb(0x2c, 0xa0, 0x2c, 0.9f),
                                1.5f});
  for (const auto& wall : encoding.walls) {
    const bool horizontal = wall.orientation == envs::PointMassWall::Orientation::horizontal;
    const Point a = horizontal ? Point{wall.from * h, wall.position * h} : Point{wall.position * h, wall.from * h};
    const Point b = horizontal ? Point{wall.to * h, wall.position * h} : Point{wall.position * h, wall.to * h};
    frame.shapes.push_back(Segment{a, b, Color::rgb(0x22, 0x22, 0x22), 4.0f});
  }
}

/// Appends a path through `positions` (any range of points: `Point`, PointMass observations)
/// with a ring at its start and a dot at its end, so direction is readable.
template <class Range>
void append_trajectory(Frame& frame, const Range& positions, Color color, float width_px = 2.0f,
                       double marker_radius = 0.02) {
  Polyline line{{}, color, width_px};
  for (const auto& p : positions) line.points.push_back(to_point(p));
  if (line.points.empty()) return;
  const Point start = line.points.front(), end = line.points.back();
  frame.shapes.push_back(std::move(line));
  frame.shapes.push_back(Circle{start, marker_radius, white, color, 1.5f});
  frame.shapes.push_back(Circle{end, marker_radius, color, color.darker(), 1.0f});
}

/// The environment with trajectory i drawn in `skill_color(skills[i])`: the standard skill
/// picture. `skills` may be empty (then trajectory i gets color i) or one per trajectory.
inline Frame point_mass_frame(const envs::PointMassEncoding& encoding, std::span<const std::vector<Point>> trajectories,
                              std::span<const int> skills = {}, int size_px = 480) {
  if (!skills.empty() && skills.size() != trajectories.size())
    throw Error::invalid("render::point_mass_frame", "skills", std::to_string(skills.size()) + " entries",
                         "none, or one per trajectory (" + std::to_string(trajectories.size()) + ")");
  Frame frame;
  frame.viewport = point_mass_viewport(encoding, size_px);
  append_point_mass(frame, encoding);
  const double marker = 0.012 * encoding.box_size;
  for (std::size_t i = 0; i < trajectories.size(); ++i)
    append_trajectory(frame, trajectories[i], skill_color(skills.empty() ? static_cast<int>(i) : skills[i]), 2.0f,
                      marker);
  return frame;
}

}  // namespace roel::render
