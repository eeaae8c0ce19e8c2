#pragma once
/// Drawing any Box2D world into a Frame: every body's fixtures (polygons, edges, chains,
/// circles) with their vertices moved by the body transform. Generic on purpose — the walker,
/// its terrain and any future Box2D environment render through the same few lines, and the
/// picture shows exactly what the physics simulates (no separate drawing model to drift).
#include <box2d/box2d.h>

#include <cmath>
#include <vector>

#include "roel/render/scene.hpp"

namespace roel::render {

/// Appends one body's fixtures: polygons filled with `fill` and outlined with `outline`,
/// circles likewise plus a radius line that shows the body's rotation, edges and chains as
/// lines in `outline`. Use it to give bodies of one world different colors (hull vs legs).
inline void append_body(Frame& frame, const b2Body& body, Color fill, Color outline, float line_width_px = 1.5f) {
  const b2Transform& xf = body.GetTransform();
  auto world = [&](const b2Vec2& local) { return to_point(b2Mul(xf, local)); };
  for (const b2Fixture* fixture = body.GetFixtureList(); fixture != nullptr; fixture = fixture->GetNext()) {
    const b2Shape* shape = fixture->GetShape();
    switch (shape->GetType()) {
      case b2Shape::e_polygon: {
        const auto* polygon = static_cast<const b2PolygonShape*>(shape);
        Polygon out{{}, fill, outline, line_width_px};
        out.points.reserve(static_cast<std::size_t>(polygon->m_count));
        for (int i = 0; i < polygon->m_count; ++i) out.points.push_back(world(polygon->m_vertices[i]));
        frame.shapes.push_back(std::move(out));
        break;
      }
      case b2Shape::e_circle: {
        const auto* circle = static_cast<const b2CircleShape*>(shape);
        const Point centre = world(circle->m_p);
        frame.shapes.push_back(Circle{centre, circle->m_radius, fill, outline, line_width_px});
        frame.shapes.push_back(
            Segment{centre, world(circle->m_p + b2Vec2(circle->m_radius, 0.0f)), outline, line_width_px});
        break;
      }
      case b2Shape::e_edge: {
        const auto* edge = static_cast<const b2EdgeShape*>(shape);
        frame.shapes.push_back(Segment{world(edge->m_vertex1), world(edge->m_vertex2), outline, line_width_px});
        break;
      }
      case b2Shape::e_chain: {
        // A loop stores its first vertex again at the end, so the polyline closes by itself.
        const auto* chain = static_cast<const b2ChainShape*>(shape);
        Polyline out{{}, outline, line_width_px};
        out.points.reserve(static_cast<std::size_t>(chain->m_count));
        for (int i = 0; i < chain->m_count; ++i) out.points.push_back(world(chain->m_vertices[i]));
        frame.shapes.push_back(std::move(out));
        break;
      }
      default: break;
    }
  }
}

/// Appends every body of `world`: static bodies (ground, terrain, obstacles) in
/// `ground_color`, dynamic and kinematic ones in `body_color`; outlines are darker shades.
/// Bodies are drawn in the world's body order (Box2D lists the newest first).
inline void append_world(Frame& frame, const b2World& world, Color body_color, Color ground_color) {
  for (const b2Body* body = world.GetBodyList(); body != nullptr; body = body->GetNext()) {
    const Color fill = body->GetType() == b2_staticBody ? ground_color : body_color;
    append_body(frame, *body, fill, fill.darker());
  }
}

/// Appends rays from `origin` to each of `ends` (lidar: the walker's hull position and its ray
/// hit points). Points may be `b2Vec2`, `Point` or Eigen 2-vectors.
template <class P, class Range>
void append_rays(Frame& frame, const P& origin, const Range& ends, Color color, float width_px = 1.0f) {
  const Point from = to_point(origin);
  for (const auto& end : ends) frame.shapes.push_back(Segment{from, to_point(end), color, width_px});
}

}  // namespace roel::render
