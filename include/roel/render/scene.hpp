#pragma once
/// The scene roel draws: a `Frame` of shapes in world coordinates plus the viewport that maps
/// them to pixels. Environments append their state to a frame (a Box2D world, a PointMass and
/// its skill trajectories); writers turn frames into SVG (always), PNG (with Cairo), a
/// filmstrip or an animated GIF. Keeping the scene plain data means a new environment needs no
/// writer code and a new writer needs no environment code.
///
/// Shapes are painted in order (painter's algorithm). Geometry is in world units with y up;
/// stroke widths and text sizes are in pixels, so lines stay visible at any zoom.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "roel/core/error.hpp"

namespace roel::render {

/// An RGBA color, channels in [0, 1], straight (not premultiplied) alpha.
struct Color {
  float r = 0.0f, g = 0.0f, b = 0.0f, a = 1.0f;

  /// From 8-bit channels, as colors are usually written down (#1f77b4 → rgb(0x1f, 0x77, 0xb4)).
  static constexpr Color rgb(std::uint8_t r8, std::uint8_t g8, std::uint8_t b8, float alpha = 1.0f) {
    return {r8 / 255.0f, g8 / 255.0f, b8 / 255.0f, alpha};
  }
  constexpr Color with_alpha(float alpha) const { return {r, g, b, alpha}; }
  /// The same hue darker (factor < 1) — outlines of filled shapes.
  constexpr Color darker(float factor = 0.6f) const { return {r * factor, g * factor, b * factor, a}; }
  bool operator==(const Color&) const = default;
};

inline constexpr Color black{0.0f, 0.0f, 0.0f, 1.0f};
inline constexpr Color white{1.0f, 1.0f, 1.0f, 1.0f};
inline constexpr Color transparent{0.0f, 0.0f, 0.0f, 0.0f};

/// A point in world coordinates (y up).
struct Point {
  double x = 0.0, y = 0.0;
  bool operator==(const Point&) const = default;
};

/// Anything with x/y — `Point`, `b2Vec2` (members) or an Eigen 2-vector (methods) — as a Point,
/// so drawing functions take trajectories and rays in whatever type the caller has.
template <class P>
Point to_point(const P& p) {
  if constexpr (requires {
                  p.x();
                  p.y();
                })
    return {static_cast<double>(p.x()), static_cast<double>(p.y())};
  else
    return {static_cast<double>(p.x), static_cast<double>(p.y)};
}

/// An axis-aligned rectangle in world coordinates.
struct Rect {
  double x_min = 0.0, y_min = 0.0, x_max = 1.0, y_max = 1.0;
  double width() const { return x_max - x_min; }
  double height() const { return y_max - y_min; }
  bool operator==(const Rect&) const = default;
};

// GCC 12 reports a false -Wmaybe-uninitialized on this struct's members when a std::variant of
// shapes is moved during vector growth at -O3 (every member has an initializer).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
/// A closed, filled polygon (Box2D fixtures, walker hull, obstacles).
struct Polygon {
  std::vector<Point> points;
  Color fill = black;
  Color stroke = transparent;
  float stroke_width_px = 1.0f;
};
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

/// An open line through points (terrain, trajectories).
struct Polyline {
  std::vector<Point> points;
  Color stroke = black;
  float width_px = 1.0f;
};

/// One straight line (edges, lidar rays, walls).
struct Segment {
  Point a, b;
  Color stroke = black;
  float width_px = 1.0f;
};

/// A disc; its radius is in world units (it is geometry, not decoration).
struct Circle {
  Point centre;
  double radius = 1.0;
  Color fill = black;
  Color stroke = transparent;
  float stroke_width_px = 1.0f;
};

/// A label anchored at its baseline's left end.
struct Text {
  Point position;
  std::string text;
  Color color = black;
  float size_px = 12.0f;
};

/// Clips every later shape to `rect` (world coordinates) until the next Clip; no rect = no
/// clip. Flat rather than nested groups, so the scene stays a plain list; a filmstrip uses it
/// to keep each panel's shapes inside the panel.
struct Clip {
  std::optional<Rect> rect;
};

using Shape = std::variant<Polygon, Polyline, Segment, Circle, Text, Clip>;

/// Which world rectangle the image shows, and the image size. The scale is uniform (circles
/// stay round): the world rectangle is fitted inside the image and centred.
struct Viewport {
  Rect world;
  int width_px = 600;
  int height_px = 400;

  void validate() const {
    if (width_px < 1 || width_px > 16384)
      throw Error::invalid("render::Viewport", "width_px", width_px, "an integer in [1, 16384]");
    if (height_px < 1 || height_px > 16384)
      throw Error::invalid("render::Viewport", "height_px", height_px, "an integer in [1, 16384]");
    if (!(world.width() > 0.0 && std::isfinite(world.width())))
      throw Error::invalid("render::Viewport", "world width", world.width(), "a finite number > 0");
    if (!(world.height() > 0.0 && std::isfinite(world.height())))
      throw Error::invalid("render::Viewport", "world height", world.height(), "a finite number > 0");
  }
  /// Pixels per world unit.
  double scale() const { return std::min(width_px / world.width(), height_px / world.height()); }
  /// World → pixel coordinates (origin top-left, y down).
  Point to_pixels(Point p) const {
    const double s = scale();
    const double offset_x = (width_px - s * world.width()) / 2;
    const double offset_y = (height_px - s * world.height()) / 2;
    return {offset_x + (p.x - world.x_min) * s, height_px - offset_y - (p.y - world.y_min) * s};
  }
};

/// One picture: shapes in world coordinates, the viewport and the background.
struct Frame {
  Viewport viewport;
  Color background = white;
  std::vector<Shape> shapes;
};

/// The bounding box of the shapes' geometry (texts count by their anchor), or nothing for
/// an empty list. Stroke widths are not included: they are in pixels.
inline std::optional<Rect> bounds(std::span<const Shape> shapes) {
  Rect box{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
           -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  bool any = false;
  auto add = [&](Point p, double r = 0.0) {
    box.x_min = std::min(box.x_min, p.x - r);
    box.y_min = std::min(box.y_min, p.y - r);
    box.x_max = std::max(box.x_max, p.x + r);
    box.y_max = std::max(box.y_max, p.y + r);
    any = true;
  };
  for (const auto& shape : shapes)
    std::visit(
        [&](const auto& s) {
          using S = std::decay_t<decltype(s)>;
          if constexpr (std::is_same_v<S, Polygon> || std::is_same_v<S, Polyline>)
            for (const auto& p : s.points) add(p);
          else if constexpr (std::is_same_v<S, Segment>) {
            add(s.a);
            add(s.b);
          } else if constexpr (std::is_same_v<S, Circle>)
            add(s.centre, s.radius);
          else if constexpr (std::is_same_v<S, Text>)
            add(s.position);
        },
        shape);
  if (!any) return std::nullopt;
  return box;
}

/// A viewport showing all of `shapes` with `margin` (fraction of the larger side) around them.
inline Viewport fit_viewport(std::span<const Shape> shapes, int width_px, int height_px, double margin = 0.05) {
  Rect box = bounds(shapes).value_or(Rect{});
  const double pad = margin * std::max(box.width(), box.height());
  const double min_extent = 1e-6;  // a single point still gets a valid viewport
  box = {box.x_min - pad - min_extent, box.y_min - pad - min_extent, box.x_max + pad + min_extent,
         box.y_max + pad + min_extent};
  Viewport viewport{box, width_px, height_px};
  viewport.validate();
  return viewport;
}

/// A categorical color for skill k: 20 hand-picked, mutually distinct colors (matplotlib's
/// tab10, then ten darker/brighter hues that differ from all of them), then golden-angle hues
/// for k ≥ 20, so any number of skills gets colors and neighbours k, k+1 never look alike.
inline Color skill_color(int k) {
  static constexpr std::array<Color, 20> palette{
      Color::rgb(0x1f, 0x77, 0xb4), Color::rgb(0xff, 0x7f, 0x0e), Color::rgb(0x2c, 0xa0, 0x2c),
      Color::rgb(0xd6, 0x27, 0x28), Color::rgb(0x94, 0x67, 0xbd), Color::rgb(0x8c, 0x56, 0x4b),
      Color::rgb(0xe3, 0x77, 0xc2), Color::rgb(0x7f, 0x7f, 0x7f), Color::rgb(0xbc, 0xbd, 0x22),
      Color::rgb(0x17, 0xbe, 0xcf), Color::rgb(0x00, 0x2b, 0x7f), Color::rgb(0xff, 0xd7, 0x00),
      Color::rgb(0x00, 0x5f, 0x39), Color::rgb(0x80, 0x00, 0x20), Color::rgb(0x4b, 0x00, 0x82),
      Color::rgb(0x00, 0xff, 0x7f), Color::rgb(0xff, 0x45, 0x00), Color::rgb(0x87, 0xce, 0xfa),
      Color::rgb(0x55, 0x6b, 0x2f), Color::rgb(0xff, 0x14, 0x93)};
  if (k < 0) throw Error::invalid("render::skill_color", "k", k, "a skill index ≥ 0");
  if (k < static_cast<int>(palette.size())) return palette[static_cast<std::size_t>(k)];
  // HSV with the golden angle between consecutive hues: far apart for any neighbours.
  const double hue = std::fmod((k - 20) * 0.38196601125 + 0.05, 1.0) * 6.0;
  const double s = 0.7, v = 0.85;
  const double c = v * s, x = c * (1 - std::abs(std::fmod(hue, 2.0) - 1)), m = v - c;
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(hue)) {
    case 0: r = c, g = x; break;
    case 1: r = x, g = c; break;
    case 2: g = c, b = x; break;
    case 3: g = x, b = c; break;
    case 4: r = x, b = c; break;
    default: r = c, b = x; break;
  }
  return {static_cast<float>(r + m), static_cast<float>(g + m), static_cast<float>(b + m), 1.0f};
}

/// A color for a continuous 2-D skill (DADS's continuous priors): hue from the direction of
/// (x, y), saturation from its length (clipped at 1), so nearby skills get nearby colors.
inline Color direction_color(double x, double y) {
  constexpr double pi = 3.14159265358979323846;
  const double hue = (std::atan2(y, x) + pi) / (2 * pi) * 6.0;
  const double s = std::clamp(std::hypot(x, y), 0.0, 1.0), v = 0.9;
  const double c = v * s, h = std::fmod(hue, 6.0), xx = c * (1 - std::abs(std::fmod(h, 2.0) - 1));
  const double m = v - c;
  double r = 0, g = 0, b = 0;
  switch (std::min(static_cast<int>(h), 5)) {
    case 0: r = c, g = xx; break;
    case 1: r = xx, g = c; break;
    case 2: g = c, b = xx; break;
    case 3: g = xx, b = c; break;
    case 4: r = xx, b = c; break;
    default: r = c, b = xx; break;
  }
  return {static_cast<float>(r + m), static_cast<float>(g + m), static_cast<float>(b + m), 1.0f};
}

namespace detail {

// Applies X = scale·x + dx, Y = scale·y + dy to a shape's geometry (stroke widths are pixels
// and stay as they are).
inline Shape transformed(const Shape& shape, double scale, double dx, double dy) {
  auto map = [&](Point p) { return Point{scale * p.x + dx, scale * p.y + dy}; };
  Shape out = shape;
  std::visit(
      [&](auto& s) {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, Polygon> || std::is_same_v<S, Polyline>)
          for (auto& p : s.points) p = map(p);
        else if constexpr (std::is_same_v<S, Segment>) {
          s.a = map(s.a);
          s.b = map(s.b);
        } else if constexpr (std::is_same_v<S, Circle>) {
          s.centre = map(s.centre);
          s.radius *= scale;
        } else if constexpr (std::is_same_v<S, Text>)
          s.position = map(s.position);
        else if constexpr (std::is_same_v<S, Clip>) {
          if (s.rect) {
            const Point lo = map({s.rect->x_min, s.rect->y_min});
            const Point hi = map({s.rect->x_max, s.rect->y_max});
            *s.rect = {lo.x, lo.y, hi.x, hi.y};
          }
        }
      },
      out);
  return out;
}

// Multiplies every color's alpha by `factor`.
inline Shape faded(const Shape& shape, float factor) {
  Shape out = shape;
  std::visit(
      [&](auto& s) {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, Polygon> || std::is_same_v<S, Circle>) {
          s.fill.a *= factor;
          s.stroke.a *= factor;
        } else if constexpr (std::is_same_v<S, Polyline> || std::is_same_v<S, Segment>)
          s.stroke.a *= factor;
        else if constexpr (std::is_same_v<S, Text>)
          s.color.a *= factor;
      },
      out);
  return out;
}

}  // namespace detail

/// A filmstrip: the frames side by side in a grid of `columns` (0 = one row), `gap_px` apart,
/// each panel clipped to its own image area and keeping its own viewport and background. The
/// result is an ordinary Frame whose world coordinates are its pixels (y up), so it is written
/// like any other frame. Panels are as large as the largest frame; smaller ones are centred.
inline Frame tile(std::span<const Frame> frames, int columns = 0, int gap_px = 4, Color background = white) {
  if (frames.empty()) throw Error("render::tile: no frames to tile");
  if (columns < 0) throw Error::invalid("render::tile", "columns", columns, "≥ 0 (0 = one row)");
  if (gap_px < 0) throw Error::invalid("render::tile", "gap_px", gap_px, "≥ 0");
  const int n = static_cast<int>(frames.size());
  const int cols = columns == 0 ? n : std::min(columns, n);
  const int rows = (n + cols - 1) / cols;
  int cell_w = 0, cell_h = 0;
  for (const auto& f : frames) {
    f.viewport.validate();
    cell_w = std::max(cell_w, f.viewport.width_px);
    cell_h = std::max(cell_h, f.viewport.height_px);
  }
  const int width = cols * cell_w + (cols - 1) * gap_px;
  const int height = rows * cell_h + (rows - 1) * gap_px;
  Frame out;
  out.viewport = {{0.0, 0.0, static_cast<double>(width), static_cast<double>(height)}, width, height};
  out.viewport.validate();
  out.background = background;
  for (int i = 0; i < n; ++i) {
    const Frame& f = frames[static_cast<std::size_t>(i)];
    const Viewport& v = f.viewport;
    // Panel's top-left corner in output pixels, then in output world (y up).
    const double left = (i % cols) * (cell_w + gap_px) + (cell_w - v.width_px) / 2.0;
    const double top = (i / cols) * (cell_h + gap_px) + (cell_h - v.height_px) / 2.0;
    const Rect panel{left, height - top - v.height_px, left + v.width_px, height - top};
    // Panel pixel (px, py) ↦ output world (left + px, height − top − py); composed with the
    // panel's world → pixel map this is X = s·x + dx, Y = s·y + dy.
    const double s = v.scale();
    const Point origin = v.to_pixels({0.0, 0.0});
    const double dx = left + origin.x, dy = height - top - origin.y;
    out.shapes.push_back(Clip{panel});
    out.shapes.push_back(Polygon{{{panel.x_min, panel.y_min},
                                  {panel.x_max, panel.y_min},
                                  {panel.x_max, panel.y_max},
                                  {panel.x_min, panel.y_max}},
                                 f.background});
    for (const auto& shape : f.shapes) {
      Shape placed = detail::transformed(shape, s, dx, dy);
      if (auto* clip = std::get_if<Clip>(&placed)) {
        // A frame's own clip still stays inside its panel; "no clip" means the panel's clip.
        Rect r = clip->rect.value_or(panel);
        r = {std::max(r.x_min, panel.x_min), std::max(r.y_min, panel.y_min), std::min(r.x_max, panel.x_max),
             std::min(r.y_max, panel.y_max)};
        r.x_max = std::max(r.x_max, r.x_min);
        r.y_max = std::max(r.y_max, r.y_min);
        clip->rect = r;
      }
      out.shapes.push_back(std::move(placed));
    }
  }
  out.shapes.push_back(Clip{});
  return out;
}

/// One image of an episode as in the paper's figures: `background` (terrain, box, goal) drawn
/// once, then the frames' shapes on top, oldest faintest — alpha rising linearly from
/// `oldest_alpha` to 1 for the newest. The frames' own viewports and backgrounds are ignored:
/// they are drawn in `background`'s.
inline Frame overlay(const Frame& background, std::span<const Frame> frames, float oldest_alpha = 0.2f) {
  if (!(oldest_alpha >= 0.0f && oldest_alpha <= 1.0f))
    throw Error::invalid("render::overlay", "oldest_alpha", oldest_alpha, "a number in [0, 1]");
  Frame out = background;
  const std::size_t n = frames.size();
  for (std::size_t i = 0; i < n; ++i) {
    const float t = n == 1 ? 1.0f : static_cast<float>(i) / static_cast<float>(n - 1);
    const float alpha = oldest_alpha + (1.0f - oldest_alpha) * t;
    for (const auto& shape : frames[i].shapes) out.shapes.push_back(detail::faded(shape, alpha));
  }
  return out;
}

}  // namespace roel::render
