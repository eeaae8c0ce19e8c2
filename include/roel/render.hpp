#pragma once
/// Rendering, one include: the scene (`Frame` and its shapes, viewports, skill colors,
/// filmstrips), SVG output, PNG / PNG sequences / animated GIF (with Cairo and ffmpeg), and
/// drawing of Box2D worlds, BipedalWalker episodes and PointMass environments.
///
/// Typical use — a skill picture of a PointMass:
///   auto frame = roel::render::point_mass_frame(env.encoding(), trajectories, skills);
///   roel::render::write_svg(frame, "skills.svg");
///   #ifdef ROEL_HAVE_CAIRO
///   roel::render::write_png(frame, "skills.png");
///   #endif
#include "roel/render/box2d.hpp"
#include "roel/render/png.hpp"
#include "roel/render/point_mass.hpp"
#include "roel/render/scene.hpp"
#include "roel/render/svg.hpp"
#include "roel/render/walker.hpp"
