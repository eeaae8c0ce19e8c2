#pragma once
/// Frames as PNG (through Cairo, when roel is built with it: ROEL_HAVE_CAIRO, CMake target
/// `roel_cairo`), PNG frame sequences, and animated GIFs through the `ffmpeg` program when it
/// is on PATH. Without Cairo only `ffmpeg_available` is declared; write SVG instead.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <variant>
#include <vector>

#include "roel/core/error.hpp"
#include "roel/io/atomic_file.hpp"
#include "roel/render/scene.hpp"

#ifdef ROEL_HAVE_CAIRO
#include <cairo.h>
#endif

namespace roel::render {

/// Whether an executable `ffmpeg` is on PATH (searched directly, without a shell), which
/// `write_gif` needs.
inline bool ffmpeg_available() {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return false;
  std::string_view rest(path);
  while (true) {
    const auto colon = rest.find(':');
    const std::string_view dir = rest.substr(0, colon);
    const std::filesystem::path candidate = std::filesystem::path(dir.empty() ? "." : std::string(dir)) / "ffmpeg";
    if (::access(candidate.c_str(), X_OK) == 0 && !std::filesystem::is_directory(candidate)) return true;
    if (colon == std::string_view::npos) return false;
    rest.remove_prefix(colon + 1);
  }
}

#ifdef ROEL_HAVE_CAIRO

/// Paints `frame` on a Cairo context whose user space is the image's pixels (origin top-left).
/// Exposed so callers can draw frames onto their own surfaces (PDF, a window).
inline void draw(cairo_t* cr, const Frame& frame) {
  const Viewport& v = frame.viewport;
  v.validate();
  const double scale = v.scale();
  auto source = [&](Color c) { cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a); };
  auto path = [&](const std::vector<Point>& points, bool closed) {
    cairo_new_path(cr);
    for (const auto& world : points) {
      const Point p = v.to_pixels(world);
      cairo_line_to(cr, p.x, p.y);  // line_to on an empty path is a move_to
    }
    if (closed) cairo_close_path(cr);
  };
  auto paint = [&](Color fill, Color stroke, float width_px) {
    if (fill.a > 0.0f) {
      source(fill);
      cairo_fill_preserve(cr);
    }
    if (stroke.a > 0.0f && width_px > 0.0f) {
      source(stroke);
      cairo_set_line_width(cr, width_px);
      cairo_stroke_preserve(cr);
    }
    cairo_new_path(cr);
  };
  cairo_save(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  source(frame.background);
  cairo_set_operator(cr, CAIRO_OPERATOR_SOURCE);
  cairo_paint(cr);
  cairo_set_operator(cr, CAIRO_OPERATOR_OVER);
  for (const auto& shape : frame.shapes) {
    std::visit(
        [&](const auto& s) {
          using S = std::decay_t<decltype(s)>;
          if constexpr (std::is_same_v<S, Polygon>) {
            path(s.points, true);
            paint(s.fill, s.stroke, s.stroke_width_px);
          } else if constexpr (std::is_same_v<S, Polyline>) {
            path(s.points, false);
            paint(transparent, s.stroke, s.width_px);
          } else if constexpr (std::is_same_v<S, Segment>) {
            path({s.a, s.b}, false);
            paint(transparent, s.stroke, s.width_px);
          } else if constexpr (std::is_same_v<S, Circle>) {
            const Point c = v.to_pixels(s.centre);
            cairo_new_path(cr);
            cairo_arc(cr, c.x, c.y, s.radius * scale, 0.0, 2 * 3.14159265358979323846);
            paint(s.fill, s.stroke, s.stroke_width_px);
          } else if constexpr (std::is_same_v<S, Text>) {
            const Point p = v.to_pixels(s.position);
            cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
            cairo_set_font_size(cr, s.size_px);
            source(s.color);
            cairo_move_to(cr, p.x, p.y);
            cairo_show_text(cr, s.text.c_str());
            cairo_new_path(cr);
          } else if constexpr (std::is_same_v<S, Clip>) {
            cairo_reset_clip(cr);
            if (s.rect) {
              const Point a = v.to_pixels({s.rect->x_min, s.rect->y_max});
              const Point b = v.to_pixels({s.rect->x_max, s.rect->y_min});
              cairo_new_path(cr);
              cairo_rectangle(cr, a.x, a.y, b.x - a.x, b.y - a.y);
              cairo_clip(cr);
            }
          }
        },
        shape);
  }
  cairo_restore(cr);
}

namespace detail {

using CairoSurface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;

// The frame drawn on a new image surface (antialiased, 32-bit ARGB); `where` names the caller.
inline CairoSurface draw_on_image(const Frame& frame, const char* where) {
  frame.viewport.validate();
  CairoSurface surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, frame.viewport.width_px, frame.viewport.height_px),
      &cairo_surface_destroy);
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
    throw Error(std::string(where) +
                ": cannot create the image: " + cairo_status_to_string(cairo_surface_status(surface.get())));
  {
    std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surface.get()), &cairo_destroy);
    draw(cr.get(), frame);
    if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
      throw Error(std::string(where) + ": drawing failed: " + cairo_status_to_string(cairo_status(cr.get())));
  }
  cairo_surface_flush(surface.get());
  return surface;
}

}  // namespace detail

/// The frame rendered and encoded as PNG bytes.
inline std::string encode_png(const Frame& frame) {
  const detail::CairoSurface surface = detail::draw_on_image(frame, "render::encode_png");
  std::string bytes;
  const auto append = [](void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
  };
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface.get(), append, &bytes);
  if (status != CAIRO_STATUS_SUCCESS)
    throw Error(std::string("render::encode_png: PNG encoding failed: ") + cairo_status_to_string(status));
  return bytes;
}

/// Pixels of a rendered frame: rows top to bottom, 3 bytes (R, G, B) per pixel — the layout of
/// an RGB array (height, width, 3), what Gymnasium's render() returns.
struct RgbImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> pixels;
};

/// The frame rendered into RGB pixels (the background is opaque, so alpha is dropped).
inline RgbImage rasterize(const Frame& frame) {
  const detail::CairoSurface surface = detail::draw_on_image(frame, "render::rasterize");
  RgbImage image{frame.viewport.width_px, frame.viewport.height_px, {}};
  image.pixels.resize(static_cast<std::size_t>(image.width_px) * static_cast<std::size_t>(image.height_px) * 3);
  const unsigned char* data = cairo_image_surface_get_data(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  std::uint8_t* out = image.pixels.data();
  for (int y = 0; y < image.height_px; ++y) {
    // Cairo's ARGB32 is one native-endian 32-bit word per pixel, alpha premultiplied.
    const auto* row = reinterpret_cast<const std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y) * stride);
    for (int x = 0; x < image.width_px; ++x) {
      const std::uint32_t p = row[x];
      *out++ = static_cast<std::uint8_t>((p >> 16) & 0xff);
      *out++ = static_cast<std::uint8_t>((p >> 8) & 0xff);
      *out++ = static_cast<std::uint8_t>(p & 0xff);
    }
  }
  return image;
}

/// Writes the frame as a PNG file, atomically.
inline void write_png(const Frame& frame, const std::filesystem::path& path) {
  io::write_file_atomically(path, encode_png(frame));
}

/// Writes frames as `<directory>/<prefix>_00000.png`, `_00001.png`, … (creating the directory)
/// and returns the paths in order — the input ffmpeg and image viewers expect.
inline std::vector<std::filesystem::path> write_png_sequence(std::span<const Frame> frames,
                                                             const std::filesystem::path& directory,
                                                             std::string_view prefix = "frame") {
  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error) throw Error(directory.string() + ": cannot create directory: " + error.message());
  std::vector<std::filesystem::path> paths;
  paths.reserve(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "_%05zu.png", i);
    paths.push_back(directory / (std::string(prefix) + name));
    write_png(frames[i], paths.back());
  }
  return paths;
}

namespace detail {

inline std::string shell_quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// A scratch directory removed with everything in it when the guard ends, also on errors.
struct ScratchDirectory {
  std::filesystem::path path;
  ScratchDirectory() {
    std::string pattern = (std::filesystem::temp_directory_path() / "roel-render-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr)
      throw Error("render: cannot create a scratch directory in " + std::filesystem::temp_directory_path().string());
    path = pattern;
  }
  ~ScratchDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
  ScratchDirectory(const ScratchDirectory&) = delete;
  ScratchDirectory& operator=(const ScratchDirectory&) = delete;
};

}  // namespace detail

/// An animated GIF of the frames at `fps` (looping), made by ffmpeg from a PNG sequence with a
/// palette computed from the whole clip (GIF has 256 colors; a per-clip palette keeps skill
/// colors true). All frames must have the same pixel size. Throws `roel::Error` when ffmpeg is
/// not on PATH or fails (the message holds ffmpeg's own error output); the target is written
/// atomically, so a failure never leaves a partial GIF.
inline void write_gif(std::span<const Frame> frames, const std::filesystem::path& path, double fps = 25.0) {
  constexpr std::string_view where = "render::write_gif";
  if (frames.empty()) throw Error(std::string(where) + ": no frames");
  if (!(fps > 0.0 && fps <= 100.0)) throw Error::invalid(where, "fps", fps, "a number in (0, 100]");
  for (const auto& f : frames)
    if (f.viewport.width_px != frames[0].viewport.width_px || f.viewport.height_px != frames[0].viewport.height_px)
      throw Error::invalid(where, "frame size",
                           std::to_string(f.viewport.width_px) + "×" + std::to_string(f.viewport.height_px),
                           "the size of the first frame, " + std::to_string(frames[0].viewport.width_px) + "×" +
                               std::to_string(frames[0].viewport.height_px));
  if (!ffmpeg_available())
    throw Error(std::string(where) + ": ffmpeg is not on PATH (install it, or write PNG frames / a filmstrip)");
  detail::ScratchDirectory scratch;
  write_png_sequence(frames, scratch.path, "frame");
  const auto gif = scratch.path / "out.gif";
  const auto log = scratch.path / "ffmpeg.log";
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.6g", fps);
  const std::string command = "ffmpeg -nostdin -hide_banner -loglevel error -y -framerate " + std::string(rate) +
                              " -i " + detail::shell_quoted((scratch.path / "frame_%05d.png").string()) +
                              " -filter_complex \"[0:v]split[a][b];[a]palettegen=stats_mode=full[p];[b][p]paletteuse\""
                              " -f gif " +
                              detail::shell_quoted(gif.string()) + " 2> " + detail::shell_quoted(log.string());
  const int status = std::system(command.c_str());
  if (status != 0 || !std::filesystem::exists(gif)) {
    std::string output;
    try {
      output = io::read_file(log);
    } catch (const Error&) {
    }
    if (output.size() > 2000) output = output.substr(output.size() - 2000);
    const int code = status == -1 ? -1 : (WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
    throw Error(std::string(where) + ": ffmpeg failed (exit status " + std::to_string(code) + ") writing " +
                path.string() + (output.empty() ? "" : ": " + output));
  }
  io::write_file_atomically(path, io::read_file(gif));
}

#endif  // ROEL_HAVE_CAIRO

}  // namespace roel::render
