#pragma once
/// Frames as SVG: plain text, no dependency, so pictures can always be written (and diffed,
/// and opened in any browser) even where Cairo is missing.
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>

#include "roel/io/atomic_file.hpp"
#include "roel/render/scene.hpp"

namespace roel::render {

namespace detail {

// Locale-independent fixed-point numbers (printf would follow LC_NUMERIC and could write
// "1,5", which is not SVG).
inline void append_number(std::string& out, double value, int precision = 2) {
  char text[64];
  const auto result = std::to_chars(text, text + sizeof text, value, std::chars_format::fixed, precision);
  out.append(text, result.ptr);
}

inline void append_color(std::string& out, std::string_view attribute, Color c) {
  auto channel = [](float v) { return static_cast<int>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f); };
  char text[16];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", channel(c.r), channel(c.g), channel(c.b));
  out += ' ';
  out += attribute;
  out += "=\"";
  out += text;
  out += '"';
  if (c.a < 1.0f) {
    out += ' ';
    out += attribute;
    out += "-opacity=\"";
    append_number(out, std::clamp(c.a, 0.0f, 1.0f), 3);
    out += '"';
  }
}

inline void append_paint(std::string& out, Color fill, Color stroke, float stroke_width_px) {
  if (fill.a > 0.0f)
    append_color(out, "fill", fill);
  else
    out += " fill=\"none\"";
  if (stroke.a > 0.0f && stroke_width_px > 0.0f) {
    append_color(out, "stroke", stroke);
    out += " stroke-width=\"";
    append_number(out, stroke_width_px);
    out += "\" stroke-linejoin=\"round\" stroke-linecap=\"round\"";
  }
}

inline void append_points(std::string& out, const std::vector<Point>& points, const Viewport& v) {
  out += " points=\"";
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point p = v.to_pixels(points[i]);
    if (i) out += ' ';
    append_number(out, p.x);
    out += ',';
    append_number(out, p.y);
  }
  out += '"';
}

inline void append_escaped(std::string& out, std::string_view text) {
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
}

}  // namespace detail

/// The frame as an SVG document, `width_px × height_px`, shapes in painting order.
inline std::string to_svg(const Frame& frame) {
  using namespace detail;
  const Viewport& v = frame.viewport;
  v.validate();
  std::string out;
  out.reserve(256 + 96 * frame.shapes.size());
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(v.width_px) + "\" height=\"" +
         std::to_string(v.height_px) + "\" viewBox=\"0 0 " + std::to_string(v.width_px) + " " +
         std::to_string(v.height_px) + "\">\n";
  if (frame.background.a > 0.0f) {
    out += "<rect width=\"100%\" height=\"100%\"";
    append_paint(out, frame.background, transparent, 0.0f);
    out += "/>\n";
  }
  int clip_id = 0;
  bool group_open = false;
  for (const auto& shape : frame.shapes) {
    std::visit(
        [&](const auto& s) {
          using S = std::decay_t<decltype(s)>;
          if constexpr (std::is_same_v<S, Polygon>) {
            out += "<polygon";
            append_points(out, s.points, v);
            append_paint(out, s.fill, s.stroke, s.stroke_width_px);
            out += "/>\n";
          } else if constexpr (std::is_same_v<S, Polyline>) {
            out += "<polyline";
            append_points(out, s.points, v);
            append_paint(out, transparent, s.stroke, s.width_px);
            out += "/>\n";
          } else if constexpr (std::is_same_v<S, Segment>) {
            const Point a = v.to_pixels(s.a), b = v.to_pixels(s.b);
            out += "<line x1=\"";
            append_number(out, a.x);
            out += "\" y1=\"";
            append_number(out, a.y);
            out += "\" x2=\"";
            append_number(out, b.x);
            out += "\" y2=\"";
            append_number(out, b.y);
            out += '"';
            append_paint(out, transparent, s.stroke, s.width_px);
            out += "/>\n";
          } else if constexpr (std::is_same_v<S, Circle>) {
            const Point c = v.to_pixels(s.centre);
            out += "<circle cx=\"";
            append_number(out, c.x);
            out += "\" cy=\"";
            append_number(out, c.y);
            out += "\" r=\"";
            append_number(out, s.radius * v.scale());
            out += '"';
            append_paint(out, s.fill, s.stroke, s.stroke_width_px);
            out += "/>\n";
          } else if constexpr (std::is_same_v<S, Text>) {
            const Point p = v.to_pixels(s.position);
            out += "<text x=\"";
            append_number(out, p.x);
            out += "\" y=\"";
            append_number(out, p.y);
            out += "\" font-family=\"sans-serif\" font-size=\"";
            append_number(out, s.size_px);
            out += '"';
            append_paint(out, s.color, transparent, 0.0f);
            out += '>';
            append_escaped(out, s.text);
            out += "</text>\n";
          } else if constexpr (std::is_same_v<S, Clip>) {
            if (group_open) out += "</g>\n";
            group_open = false;
            if (s.rect) {
              const Point a = v.to_pixels({s.rect->x_min, s.rect->y_max});
              const Point b = v.to_pixels({s.rect->x_max, s.rect->y_min});
              const std::string id = "clip" + std::to_string(clip_id++);
              out += "<clipPath id=\"" + id + "\"><rect x=\"";
              append_number(out, a.x);
              out += "\" y=\"";
              append_number(out, a.y);
              out += "\" width=\"";
              append_number(out, b.x - a.x);
              out += "\" height=\"";
              append_number(out, b.y - a.y);
              out += "\"/></clipPath>\n<g clip-path=\"url(#" + id + ")\">\n";
              group_open = true;
            }
          }
        },
        shape);
  }
  if (group_open) out += "</g>\n";
  out += "</svg>\n";
  return out;
}

/// Writes `to_svg(frame)` to `path` atomically (never a half-written file).
inline void write_svg(const Frame& frame, const std::filesystem::path& path) {
  io::write_file_atomically(path, to_svg(frame));
}

}  // namespace roel::render
