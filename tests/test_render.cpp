// Rendering: the scene and viewport, SVG, PNG (Cairo), filmstrips, GIF (ffmpeg), Box2D worlds
// and PointMass pictures.
//
// Set ROEL_RENDER_DIR to keep the pictures the last test case draws (docs/img is made so:
// `ROEL_RENDER_DIR=docs/img build/tests/roel_test_render -tc='*documentation*'`).
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <box2d/box2d.h>

#include <roel/envs/bipedal_walker.hpp>
#include <roel/io/atomic_file.hpp>
#include <roel/render.hpp>

namespace {

namespace render = roel::render;
namespace fs = std::filesystem;
using render::Color;
using render::Frame;
using render::Point;

// A fresh directory per test process, removed at exit.
struct TestDirectory {
  fs::path path = fs::temp_directory_path() / ("roel_test_render_" + std::to_string(::getpid()));
  TestDirectory() { fs::create_directories(path); }
  ~TestDirectory() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};
const fs::path& scratch() {
  static TestDirectory directory;
  return directory.path;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

Frame unit_frame(int width = 100, int height = 100) {
  Frame frame;
  frame.viewport = {{0.0, 0.0, 1.0, 1.0}, width, height};
  return frame;
}

bool near(Point a, Point b, double tolerance = 1e-4) {
  return std::abs(a.x - b.x) < tolerance && std::abs(a.y - b.y) < tolerance;
}

// A box of half extents (1, 0.5) on a static chain: the scene the Box2D tests draw.
struct SmallWorld {
  b2World world{b2Vec2(0.0f, -10.0f)};
  b2Body* box = nullptr;
  b2Body* ground = nullptr;
  SmallWorld(b2Vec2 box_position = {2.0f, 3.0f}, float box_angle = 0.0f) {
    b2BodyDef ground_def;
    ground = world.CreateBody(&ground_def);
    // Box2D 2.4 chains are one-sided (they stop what is on the right of their direction), so
    // the ground runs right to left to hold bodies from above.
    std::vector<b2Vec2> terrain;
    for (int i = 40; i >= 0; --i)
      terrain.emplace_back(-5.0f + 0.5f * i, 0.3f * std::sin(0.7f * i) + (i > 28 ? 0.15f * (i - 28) : 0.0f));
    b2ChainShape chain;
    chain.CreateChain(terrain.data(), static_cast<int>(terrain.size()),
                      terrain.front() + (terrain.front() - terrain[1]),
                      terrain.back() + (terrain.back() - terrain[terrain.size() - 2]));
    ground->CreateFixture(&chain, 0.0f);

    b2BodyDef box_def;
    box_def.type = b2_dynamicBody;
    box_def.position = box_position;
    box_def.angle = box_angle;
    box = world.CreateBody(&box_def);
    b2PolygonShape shape;
    shape.SetAsBox(1.0f, 0.5f);
    box->CreateFixture(&shape, 1.0f);
  }
  void add_ball(b2Vec2 position, float radius) {
    b2BodyDef def;
    def.type = b2_dynamicBody;
    def.position = position;
    b2Body* ball = world.CreateBody(&def);
    b2CircleShape circle;
    circle.m_radius = radius;
    ball->CreateFixture(&circle, 1.0f);
  }
  void add_edge(b2Vec2 a, b2Vec2 b) {
    b2BodyDef def;
    b2Body* body = world.CreateBody(&def);
    b2EdgeShape edge;
    edge.SetTwoSided(a, b);
    body->CreateFixture(&edge, 0.0f);
  }
};

template <class S>
std::vector<S> shapes_of(const Frame& frame) {
  std::vector<S> out;
  for (const auto& shape : frame.shapes)
    if (const auto* s = std::get_if<S>(&shape)) out.push_back(*s);
  return out;
}

// Nearest hit of a ray against static fixtures (what the walker's lidar does against terrain).
struct NearestHit : b2RayCastCallback {
  b2Vec2 point;
  float fraction = 1.0f;
  float ReportFixture(b2Fixture* fixture, const b2Vec2& p, const b2Vec2&, float f) override {
    if (fixture->GetBody()->GetType() != b2_staticBody) return -1.0f;
    point = p;
    fraction = f;
    return f;
  }
};

#ifdef ROEL_HAVE_CAIRO
struct Image {
  cairo_surface_t* surface;
  explicit Image(const fs::path& path) : surface(cairo_image_surface_create_from_png(path.c_str())) {}
  ~Image() { cairo_surface_destroy(surface); }
  bool ok() const { return cairo_surface_status(surface) == CAIRO_STATUS_SUCCESS; }
  int width() const { return cairo_image_surface_get_width(surface); }
  int height() const { return cairo_image_surface_get_height(surface); }
  // (r, g, b, a) in 0..255 at pixel (x, y); Cairo stores premultiplied native-endian ARGB32.
  std::array<int, 4> pixel(int x, int y) const {
    cairo_surface_flush(surface);
    const unsigned char* data = cairo_image_surface_get_data(surface);
    const int stride = cairo_image_surface_get_stride(surface);
    const auto p = *reinterpret_cast<const std::uint32_t*>(data + y * stride + 4 * x);
    return {static_cast<int>((p >> 16) & 255), static_cast<int>((p >> 8) & 255), static_cast<int>(p & 255),
            static_cast<int>(p >> 24)};
  }
};
#endif

}  // namespace

TEST_CASE("the viewport maps world corners to image corners with y flipped") {
  const render::Viewport v{{-2.0, 1.0, 2.0, 3.0}, 400, 200};
  CHECK(near(v.to_pixels({-2.0, 1.0}), {0.0, 200.0}));
  CHECK(near(v.to_pixels({2.0, 3.0}), {400.0, 0.0}));
  CHECK(v.scale() == doctest::Approx(100.0));
}

TEST_CASE("the viewport keeps circles round by centring a world of another aspect") {
  const render::Viewport v{{0.0, 0.0, 1.0, 1.0}, 300, 100};  // square world in a wide image
  CHECK(v.scale() == doctest::Approx(100.0));
  CHECK(near(v.to_pixels({0.0, 0.0}), {100.0, 100.0}));
  CHECK(near(v.to_pixels({1.0, 1.0}), {200.0, 0.0}));
}

TEST_CASE("an empty or oversized viewport is refused") {
  Frame frame = unit_frame();
  frame.viewport.world.x_max = frame.viewport.world.x_min;
  CHECK_THROWS_AS(render::to_svg(frame), roel::Error);
  frame = unit_frame(0, 10);
  CHECK_THROWS_AS(render::to_svg(frame), roel::Error);
}

TEST_CASE("SVG has one element per shape, in painting order") {
  Frame frame = unit_frame();
  frame.shapes.push_back(render::Polygon{{{0.1, 0.1}, {0.9, 0.1}, {0.5, 0.9}}, render::black});
  frame.shapes.push_back(render::Polyline{{{0.0, 0.0}, {0.5, 0.5}, {1.0, 0.0}}});
  frame.shapes.push_back(render::Segment{{0.0, 1.0}, {1.0, 0.0}});
  frame.shapes.push_back(render::Circle{{0.5, 0.5}, 0.25});
  frame.shapes.push_back(render::Text{{0.1, 0.1}, "skill 3"});
  const std::string svg = render::to_svg(frame);
  CHECK(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"100\" height=\"100\""));
  CHECK(count(svg, "<polygon") == 1);
  CHECK(count(svg, "<polyline") == 1);
  CHECK(count(svg, "<line") == 1);
  CHECK(count(svg, "<circle") == 1);
  CHECK(count(svg, "<text") == 1);
  CHECK(svg.find("<polygon") < svg.find("<polyline"));
  CHECK(svg.find("<line") < svg.find("<circle"));
  CHECK(svg.find("<circle") < svg.find("<text"));
  CHECK(svg.find("points=\"10.00,90.00 90.00,90.00 50.00,10.00\"") != std::string::npos);
  CHECK(svg.find("r=\"25.00\"") != std::string::npos);  // the radius is scaled to pixels
  CHECK(svg.ends_with("</svg>\n"));
}

TEST_CASE("SVG writes colors as hex, with an opacity only when translucent") {
  Frame frame = unit_frame();
  frame.shapes.push_back(render::Circle{{0.5, 0.5}, 0.1, Color::rgb(0x1f, 0x77, 0xb4)});
  frame.shapes.push_back(render::Circle{{0.5, 0.5}, 0.1, Color::rgb(0xff, 0x00, 0x00, 0.5f)});
  const std::string svg = render::to_svg(frame);
  CHECK(svg.find("fill=\"#1f77b4\"/>") != std::string::npos);
  CHECK(svg.find("fill=\"#ff0000\" fill-opacity=\"0.500\"") != std::string::npos);
}

TEST_CASE("SVG escapes markup in text") {
  Frame frame = unit_frame();
  frame.shapes.push_back(render::Text{{0.0, 0.0}, "a<b & \"c\""});
  CHECK(render::to_svg(frame).find(">a&lt;b &amp; &quot;c&quot;</text>") != std::string::npos);
}

TEST_CASE("SVG wraps shapes after a clip in a clipped group until the next clip") {
  Frame frame = unit_frame();
  frame.shapes.push_back(render::Clip{render::Rect{0.0, 0.0, 0.5, 0.5}});
  frame.shapes.push_back(render::Circle{{0.5, 0.5}, 0.25});
  frame.shapes.push_back(render::Clip{});
  frame.shapes.push_back(render::Circle{{0.5, 0.5}, 0.1});
  const std::string svg = render::to_svg(frame);
  CHECK(svg.find("<clipPath id=\"clip0\"><rect x=\"0.00\" y=\"50.00\" width=\"50.00\" height=\"50.00\"/>") !=
        std::string::npos);
  const auto group = svg.find("<g clip-path=\"url(#clip0)\">");
  const auto close = svg.find("</g>");
  REQUIRE(group != std::string::npos);
  REQUIRE(close != std::string::npos);
  CHECK(svg.find("r=\"25.00\"") > group);
  CHECK(svg.find("r=\"25.00\"") < close);
  CHECK(svg.find("r=\"10.00\"") > close);
}

TEST_CASE("write_svg writes the document to the file") {
  Frame frame = unit_frame();
  frame.shapes.push_back(render::Circle{{0.5, 0.5}, 0.25});
  const auto path = scratch() / "one.svg";
  render::write_svg(frame, path);
  CHECK(roel::io::read_file(path) == render::to_svg(frame));
}

TEST_CASE("skill_color gives 40 mutually distinct colors") {
  std::vector<Color> colors;
  for (int k = 0; k < 40; ++k) colors.push_back(render::skill_color(k));
  double closest = 1e9;
  for (std::size_t i = 0; i < colors.size(); ++i)
    for (std::size_t j = i + 1; j < colors.size(); ++j) {
      const double d = std::hypot(colors[i].r - colors[j].r, colors[i].g - colors[j].g, colors[i].b - colors[j].b);
      closest = std::min(closest, d);
    }
  CHECK(closest > 0.04);
  double closest_neighbours = 1e9;  // consecutive skills must be far apart, not merely different
  for (std::size_t i = 0; i + 1 < colors.size(); ++i)
    closest_neighbours = std::min<double>(
        closest_neighbours,
        std::hypot(colors[i].r - colors[i + 1].r, colors[i].g - colors[i + 1].g, colors[i].b - colors[i + 1].b));
  CHECK(closest_neighbours > 0.25);
}

TEST_CASE("skill_color refuses a negative skill index") { CHECK_THROWS_AS(render::skill_color(-1), roel::Error); }

TEST_CASE("direction_color separates opposite directions and greys out the zero skill") {
  const Color east = render::direction_color(1, 0), west = render::direction_color(-1, 0);
  CHECK(std::hypot(east.r - west.r, east.g - west.g, east.b - west.b) > 0.5);
  const Color zero = render::direction_color(0, 0);
  CHECK(zero.r == zero.g);
  CHECK(zero.g == zero.b);
}

TEST_CASE("bounds covers every shape's geometry, circles by their radius") {
  std::vector<render::Shape> shapes{render::Segment{{-1.0, 2.0}, {3.0, 2.5}}, render::Circle{{0.0, 0.0}, 0.5}};
  const auto box = render::bounds(shapes);
  REQUIRE(box.has_value());
  CHECK(*box == render::Rect{-1.0, -0.5, 3.0, 2.5});
  CHECK_FALSE(render::bounds(std::vector<render::Shape>{}).has_value());
}

TEST_CASE("fit_viewport shows all shapes with a margin") {
  std::vector<render::Shape> shapes{render::Segment{{0.0, 0.0}, {10.0, 5.0}}};
  const auto v = render::fit_viewport(shapes, 200, 100, 0.1);
  CHECK(v.world.x_min < -0.99);
  CHECK(v.world.x_max > 10.99);
  CHECK(v.to_pixels({0.0, 0.0}).x > 0.0);
  CHECK(v.to_pixels({10.0, 0.0}).x < 200.0);
}

TEST_CASE("tile places frames side by side, each shape where its own viewport put it") {
  std::vector<Frame> frames(3, unit_frame(100, 80));
  for (auto& f : frames) f.shapes.push_back(render::Circle{{0.5, 0.5}, 0.1});
  const Frame strip = render::tile(frames, 0, 10);
  CHECK(strip.viewport.width_px == 3 * 100 + 2 * 10);
  CHECK(strip.viewport.height_px == 80);
  const auto circles = shapes_of<render::Circle>(strip);
  REQUIRE(circles.size() == 3);
  // Frame 2's circle centre is at pixel (50, 40) of its panel, which starts at x = 220.
  CHECK(near(strip.viewport.to_pixels(circles[2].centre), {270.0, 40.0}));
  CHECK(circles[2].radius * strip.viewport.scale() == doctest::Approx(8.0));  // 0.1 × 80 px
}

TEST_CASE("tile wraps into rows of the given column count") {
  const std::vector<Frame> frames(5, unit_frame(50, 40));
  const Frame grid = render::tile(frames, 2, 0);
  CHECK(grid.viewport.width_px == 100);
  CHECK(grid.viewport.height_px == 120);
}

TEST_CASE("tile clips every panel to its own area") {
  std::vector<Frame> frames(2, unit_frame(100, 100));
  const Frame strip = render::tile(frames, 0, 4);
  const auto clips = shapes_of<render::Clip>(strip);
  REQUIRE(clips.size() == 3);  // one per panel, then clipping off
  REQUIRE(clips[1].rect.has_value());
  CHECK(*clips[1].rect == render::Rect{104.0, 0.0, 204.0, 100.0});
  CHECK_FALSE(clips[2].rect.has_value());
}

TEST_CASE("tile refuses an empty frame list") { CHECK_THROWS_AS(render::tile(std::vector<Frame>{}), roel::Error); }

TEST_CASE("overlay draws the background once and fades older frames") {
  Frame background = unit_frame();
  background.shapes.push_back(render::Segment{{0.0, 0.0}, {1.0, 0.0}});
  std::vector<Frame> frames(3, unit_frame());
  for (auto& f : frames) f.shapes.push_back(render::Circle{{0.5, 0.5}, 0.1, render::black});
  const Frame image = render::overlay(background, frames, 0.2f);
  CHECK(shapes_of<render::Segment>(image).size() == 1);
  const auto circles = shapes_of<render::Circle>(image);
  REQUIRE(circles.size() == 3);
  CHECK(circles[0].fill.a == doctest::Approx(0.2));
  CHECK(circles[1].fill.a == doctest::Approx(0.6));
  CHECK(circles[2].fill.a == doctest::Approx(1.0));
}

TEST_CASE("append_world transforms a known body's vertices by its position and angle") {
  const float quarter_turn = 1.5707963267948966f;
  SmallWorld scene({2.0f, 3.0f}, quarter_turn);
  Frame frame = unit_frame();
  render::append_world(frame, scene.world, render::skill_color(0), Color::rgb(0x80, 0x80, 0x80));
  const auto polygons = shapes_of<render::Polygon>(frame);
  REQUIRE(polygons.size() == 1);
  // Local corners (±1, ±0.5) turned a quarter (x, y) → (−y, x), then moved to (2, 3).
  const std::vector<Point> expected{{2.5, 2.0}, {2.5, 4.0}, {1.5, 4.0}, {1.5, 2.0}};
  REQUIRE(polygons[0].points.size() == 4);
  for (const auto& corner : expected)
    CHECK(std::any_of(polygons[0].points.begin(), polygons[0].points.end(),
                      [&](Point p) { return near(p, corner, 1e-5); }));
  CHECK(polygons[0].fill == render::skill_color(0));
}

TEST_CASE("append_world draws chains, edges and circles, static bodies in the ground color") {
  SmallWorld scene;
  scene.add_ball({-1.0f, 2.0f}, 0.4f);
  scene.add_edge({-3.0f, -1.0f}, {3.0f, -1.0f});
  const Color ground = Color::rgb(0x55, 0x55, 0x55);
  Frame frame = unit_frame();
  render::append_world(frame, scene.world, render::skill_color(1), ground);
  const auto chains = shapes_of<render::Polyline>(frame);
  REQUIRE(chains.size() == 1);
  CHECK(chains[0].points.size() == 41);
  CHECK(chains[0].stroke == ground.darker());
  const auto circles = shapes_of<render::Circle>(frame);
  REQUIRE(circles.size() == 1);
  CHECK(near(circles[0].centre, {-1.0, 2.0}));
  CHECK(circles[0].radius == doctest::Approx(0.4));
  const auto segments = shapes_of<render::Segment>(frame);  // the edge + the ball's radius line
  CHECK(segments.size() == 2);
  CHECK(std::any_of(segments.begin(), segments.end(), [](const render::Segment& s) {
    return near(s.a, {-3.0, -1.0}) && near(s.b, {3.0, -1.0});
  }));
}

TEST_CASE("append_rays draws one segment per ray from the origin") {
  Frame frame = unit_frame();
  const std::vector<b2Vec2> ends{{1.0f, -1.0f}, {2.0f, -1.5f}, {3.0f, 0.0f}};
  render::append_rays(frame, b2Vec2(0.5f, 0.5f), ends, Color::rgb(0xff, 0, 0));
  const auto rays = shapes_of<render::Segment>(frame);
  REQUIRE(rays.size() == 3);
  CHECK(near(rays[1].a, {0.5, 0.5}));
  CHECK(near(rays[1].b, {2.0, -1.5}));
}

TEST_CASE("the PointMass drawing shows the box, the goal and every wall where they are") {
  roel::envs::PointMassEncoding enc;
  enc.box_size = 4.0;
  enc.goal = {0.5, -0.5, 0.1};
  enc.walls = {{roel::envs::PointMassWall::Orientation::vertical, 0.25, -0.5, 0.5},
               {roel::envs::PointMassWall::Orientation::horizontal, -0.75, -1.0, 0.0}};
  Frame frame;
  frame.viewport = render::point_mass_viewport(enc, 200);
  render::append_point_mass(frame, enc);
  const auto box = shapes_of<render::Polygon>(frame);
  REQUIRE(box.size() == 1);
  CHECK(render::bounds(frame.shapes)->x_max == doctest::Approx(2.0));
  const auto goal = shapes_of<render::Circle>(frame);
  REQUIRE(goal.size() == 1);
  CHECK(near(goal[0].centre, {1.0, -1.0}));
  CHECK(goal[0].radius == doctest::Approx(0.2));
  const auto walls = shapes_of<render::Segment>(frame);
  REQUIRE(walls.size() == 2);
  CHECK(near(walls[0].a, {0.5, -1.0}));
  CHECK(near(walls[0].b, {0.5, 1.0}));
  CHECK(near(walls[1].a, {-2.0, -1.5}));
  CHECK(near(walls[1].b, {0.0, -1.5}));
  // The box with its margin fills the square image.
  CHECK(frame.viewport.to_pixels({-2.0, 2.0}).x == doctest::Approx(200 * 0.04 / 1.08));
}

TEST_CASE("append_trajectory draws the path with a start ring and an end dot") {
  Frame frame = unit_frame();
  const std::vector<Eigen::Vector2f> positions{{0.0f, 0.0f}, {0.1f, 0.2f}, {0.3f, 0.3f}};
  render::append_trajectory(frame, positions, render::skill_color(2));
  const auto lines = shapes_of<render::Polyline>(frame);
  REQUIRE(lines.size() == 1);
  CHECK(lines[0].points.size() == 3);
  CHECK(lines[0].stroke == render::skill_color(2));
  const auto markers = shapes_of<render::Circle>(frame);
  REQUIRE(markers.size() == 2);
  CHECK(near(markers[0].centre, {0.0, 0.0}));
  CHECK(markers[0].fill == render::white);
  CHECK(near(markers[1].centre, {0.3, 0.3}, 1e-6));
  CHECK(markers[1].fill == render::skill_color(2));
}

TEST_CASE("point_mass_frame colors trajectories by their skill") {
  const std::vector<std::vector<Point>> paths{{{0, 0}, {0.5, 0}}, {{0, 0}, {0, 0.5}}};
  const std::vector<int> skills{7, 3};
  const Frame frame = render::point_mass_frame(roel::envs::PointMassEncoding{}, paths, skills);
  const auto lines = shapes_of<render::Polyline>(frame);
  REQUIRE(lines.size() == 2);
  CHECK(lines[0].stroke == render::skill_color(7));
  CHECK(lines[1].stroke == render::skill_color(3));
  const std::vector<int> wrong{1};
  CHECK_THROWS_AS(render::point_mass_frame(roel::envs::PointMassEncoding{}, paths, wrong), roel::Error);
}

roel::envs::TerrainEncoding rough_pitted_stumped() {
  roel::envs::TerrainEncoding e;
  e.ground_roughness = 3.0;
  e.pit_gap = {1.0, 2.5};
  e.stump_width = {1.0, 2.0};
  e.stump_height = {0.5, 1.5};
  e.stump_float = {0.0, 1.0};
  return e;
}

TEST_CASE("walker_frame draws the hull where the hull body is, in the skill's color") {
  roel::envs::BipedalWalker walker(rough_pitted_stumped(), 3);
  roel::Rng rng(1);
  walker.reset(rng);
  const Frame frame = render::walker_frame(walker, render::skill_color(4));
  const auto polygons = shapes_of<render::Polygon>(frame);
  const auto hull = std::find_if(polygons.begin(), polygons.end(),
                                 [](const render::Polygon& p) { return p.fill == render::skill_color(4); });
  REQUIRE(hull != polygons.end());
  REQUIRE(hull->points.size() == 5);  // HULL_POLY
  Point centre;
  for (const auto& p : hull->points) centre = {centre.x + p.x / 5, centre.y + p.y / 5};
  const b2Vec2 position = walker.hull_position();
  CHECK(std::abs(centre.x - position.x) < 0.5);
  CHECK(std::abs(centre.y - position.y) < 0.3);
}

TEST_CASE("walker_frame draws the ten lidar rays from the hull to their hits") {
  roel::envs::BipedalWalker walker(rough_pitted_stumped(), 3);
  roel::Rng rng(1);
  walker.reset(rng);
  const Frame frame = render::walker_frame(walker, render::skill_color(0));
  std::vector<render::Segment> rays;
  for (const auto& s : shapes_of<render::Segment>(frame))
    if (s.stroke == render::WalkerPalette{}.lidar) rays.push_back(s);
  REQUIRE(rays.size() == 10);
  for (int i = 0; i < 10; ++i) {
    CHECK(near(rays[i].a, render::to_point(walker.lidar()[i].start)));
    CHECK(near(rays[i].b, render::to_point(walker.lidar()[i].point)));
  }
}

TEST_CASE("the walker viewport follows the hull, a fifth from the left edge") {
  roel::envs::BipedalWalker walker(roel::envs::TerrainEncoding::normal(), 3);
  roel::Rng rng(1);
  walker.reset(rng);
  const auto v = render::walker_viewport(walker, 600, 400);
  CHECK(v.world.width() == doctest::Approx(20.0));  // gym's window by default
  CHECK(v.to_pixels(render::to_point(walker.hull_position())).x == doctest::Approx(120.0));
  const auto zoomed = render::walker_viewport(walker, 300, 200, 9.0);
  CHECK(zoomed.world.width() == doctest::Approx(9.0));
  CHECK(zoomed.world.height() == doctest::Approx(6.0));
  // The ground (flat at TERRAIN_HEIGHT on the start pad) sits a third of the way up.
  CHECK(zoomed.to_pixels({walker.hull_position().x, roel::envs::walker::terrain_height}).y ==
        doctest::Approx(200.0 * 2 / 3).epsilon(0.02));
}

TEST_CASE("append_walker_terrain fills the ground and draws every obstacle polygon") {
  const roel::envs::Terrain terrain = roel::envs::generate_terrain(rough_pitted_stumped(), 8);
  Frame frame;
  render::append_walker_terrain(frame, terrain);
  const auto polygons = shapes_of<render::Polygon>(frame);
  REQUIRE(polygons.size() == 1 + terrain.polygons.size());
  CHECK(polygons[0].points.size() == terrain.ground.size() + 2);  // surface + two bottom corners
  CHECK(polygons[0].fill == render::WalkerPalette{}.ground);
  CHECK(terrain.polygons.size() > 3);
  CHECK(near(polygons[1].points[2], {terrain.polygons[0].vertices[2].x, terrain.polygons[0].vertices[2].y}));
}

#ifdef ROEL_HAVE_CAIRO

TEST_CASE("a PNG has the frame's pixel size") {
  Frame frame = unit_frame(123, 45);
  frame.shapes.push_back(render::Circle{{0.5, 0.5}, 0.3});
  const auto path = scratch() / "size.png";
  render::write_png(frame, path);
  const Image image(path);
  REQUIRE(image.ok());
  CHECK(image.width() == 123);
  CHECK(image.height() == 45);
}

TEST_CASE("PNG pixels show a filled polygon where the viewport puts it") {
  Frame frame = unit_frame(100, 100);
  frame.background = render::white;
  // Lower-left quarter of the world in red: pixels x < 50, y > 50.
  frame.shapes.push_back(
      render::Polygon{{{0.0, 0.0}, {0.5, 0.0}, {0.5, 0.5}, {0.0, 0.5}}, Color::rgb(0xff, 0x00, 0x00)});
  const auto path = scratch() / "quarter.png";
  render::write_png(frame, path);
  const Image image(path);
  REQUIRE(image.ok());
  CHECK(image.pixel(20, 80) == std::array<int, 4>{255, 0, 0, 255});
  CHECK(image.pixel(80, 20) == std::array<int, 4>{255, 255, 255, 255});
  CHECK(image.pixel(80, 80) == std::array<int, 4>{255, 255, 255, 255});
}

TEST_CASE("rasterized RGB pixels are the PNG's, row by row from the top") {
  Frame frame = unit_frame(100, 60);
  frame.background = render::white;
  frame.shapes.push_back(
      render::Polygon{{{0.0, 0.0}, {0.5, 0.0}, {0.5, 0.5}, {0.0, 0.5}}, Color::rgb(0x20, 0x80, 0xe0)});
  const render::RgbImage rgb = render::rasterize(frame);
  REQUIRE(rgb.pixels.size() == 100u * 60u * 3u);
  const auto path = scratch() / "rgb.png";
  render::write_png(frame, path);
  const Image image(path);
  REQUIRE(image.ok());
  for (int y = 0; y < 60; y += 7)
    for (int x = 0; x < 100; x += 9) {
      const std::size_t i = (static_cast<std::size_t>(y) * 100 + static_cast<std::size_t>(x)) * 3;
      const auto png = image.pixel(x, y);
      CHECK(std::array<int, 3>{rgb.pixels[i], rgb.pixels[i + 1], rgb.pixels[i + 2]} ==
            std::array<int, 3>{png[0], png[1], png[2]});
    }
}

TEST_CASE("PNG clipping hides what lies outside the clip rectangle") {
  Frame frame = unit_frame(100, 100);
  frame.shapes.push_back(render::Clip{render::Rect{0.0, 0.0, 0.5, 1.0}});
  frame.shapes.push_back(render::Circle{{0.5, 0.5}, 0.4, render::black});
  const auto path = scratch() / "clip.png";
  render::write_png(frame, path);
  const Image image(path);
  REQUIRE(image.ok());
  CHECK(image.pixel(40, 50) == std::array<int, 4>{0, 0, 0, 255});
  CHECK(image.pixel(60, 50) == std::array<int, 4>{255, 255, 255, 255});
}

TEST_CASE("a walker frame's PNG shows the hull in the skill's colour, ground below the surface, sky above") {
  roel::envs::BipedalWalker walker(roel::envs::TerrainEncoding::normal(), 3);
  roel::Rng rng(1);
  walker.reset(rng);
  const Color skill = render::skill_color(4);
  const render::WalkerPalette palette;
  const Frame frame = render::walker_frame(walker, skill, 300, 200, 9.0);
  const auto path = scratch() / "walker_pixels.png";
  render::write_png(frame, path);
  const Image image(path);
  REQUIRE(image.ok());
  // Expected colours straight from the palette's 0..1 components, not from the rasterizer.
  auto rgba = [](const Color& c) {
    return std::array<int, 4>{static_cast<int>(std::lround(255 * c.r)), static_cast<int>(std::lround(255 * c.g)),
                              static_cast<int>(std::lround(255 * c.b)), 255};
  };
  auto pixel_at = [&](double x, double y) {
    const auto p = frame.viewport.to_pixels({x, y});
    REQUIRE(p.x >= 0.0);
    REQUIRE(p.x < image.width());
    REQUIRE(p.y >= 0.0);
    REQUIRE(p.y < image.height());
    return image.pixel(static_cast<int>(p.x), static_cast<int>(p.y));
  };
  const auto hull = walker.hull_position();
  CHECK(pixel_at(hull.x, hull.y) == rgba(skill));  // the hull is drawn last, over its lidar
  // The start pad is flat at TERRAIN_HEIGHT: a metre under it is ground; a metre over the hull
  // and three metres ahead (above every lidar ray, which point down) is sky.
  CHECK(pixel_at(hull.x, roel::envs::walker::terrain_height - 1.0) == rgba(palette.ground));
  CHECK(pixel_at(hull.x + 3.0, hull.y + 1.0) == rgba(palette.sky));
  CHECK(image.pixel(0, 0) == rgba(palette.sky));
}

TEST_CASE("write_png_sequence writes numbered frames in order") {
  std::vector<Frame> frames(3, unit_frame(20, 10));
  const auto paths = render::write_png_sequence(frames, scratch() / "sequence", "step");
  REQUIRE(paths.size() == 3);
  CHECK(paths[2].filename() == "step_00002.png");
  for (const auto& p : paths) CHECK(Image(p).ok());
}

TEST_CASE("write_gif makes an animated GIF when ffmpeg is on PATH, and says so when not") {
  std::vector<Frame> frames;
  for (int i = 0; i < 5; ++i) {
    Frame f = unit_frame(64, 48);
    f.shapes.push_back(render::Circle{{0.2 + 0.15 * i, 0.5}, 0.1, render::skill_color(i)});
    frames.push_back(f);
  }
  const auto path = scratch() / "moving.gif";
#ifdef ROEL_EXPECT_FFMPEG
  REQUIRE(render::ffmpeg_available());  // the build was told ffmpeg is there (ROEL_REQUIRE)
#endif
  if (render::ffmpeg_available()) {
    render::write_gif(frames, path, 10.0);
    const std::string bytes = roel::io::read_file(path);
    CHECK(bytes.starts_with("GIF89a"));
    // Logical screen width and height, little-endian 16-bit, right after the signature.
    CHECK((static_cast<unsigned char>(bytes[6]) | static_cast<unsigned char>(bytes[7]) << 8) == 64);
    CHECK((static_cast<unsigned char>(bytes[8]) | static_cast<unsigned char>(bytes[9]) << 8) == 48);
  } else {
    CHECK_THROWS_WITH_AS(render::write_gif(frames, path), doctest::Contains("ffmpeg is not on PATH"), roel::Error);
  }
}

TEST_CASE("write_gif reports a failing ffmpeg as roel::Error with its output") {
  // A fake ffmpeg that fails, first on PATH for this test only.
  const auto bin = scratch() / "fake-bin";
  fs::create_directories(bin);
  roel::io::write_file_atomically(bin / "ffmpeg", "#!/bin/sh\necho 'simulated codec failure' >&2\nexit 3\n");
  fs::permissions(bin / "ffmpeg", fs::perms::owner_all);
  const std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "";
  ::setenv("PATH", (bin.string() + ":" + old_path).c_str(), 1);
  const std::vector<Frame> frames(2, unit_frame(16, 16));
  const auto path = scratch() / "failed.gif";
  std::string message;
  try {
    render::write_gif(frames, path);
  } catch (const roel::Error& error) {
    message = error.what();
  }
  ::setenv("PATH", old_path.c_str(), 1);
  CHECK(message.find("exit status 3") != std::string::npos);
  CHECK(message.find("simulated codec failure") != std::string::npos);
  CHECK_FALSE(fs::exists(path));
}

TEST_CASE("write_gif refuses frames of different sizes") {
  const std::vector<Frame> frames{unit_frame(16, 16), unit_frame(16, 17)};
  CHECK_THROWS_WITH_AS(render::write_gif(frames, scratch() / "mixed.gif"), doctest::Contains("frame size"),
                       roel::Error);
}

#endif  // ROEL_HAVE_CAIRO

TEST_CASE("the documentation pictures render: PointMass skills and a Box2D scene") {
  const char* render_dir = std::getenv("ROEL_RENDER_DIR");
  const fs::path out = render_dir ? fs::path(render_dir) : scratch() / "docs";
  fs::create_directories(out);
  std::vector<fs::path> written;
  auto save = [&](const Frame& frame, const std::string& stem) {
    render::write_svg(frame, out / (stem + ".svg"));
    written.push_back(out / (stem + ".svg"));
#ifdef ROEL_HAVE_CAIRO
    render::write_png(frame, out / (stem + ".png"));
    written.push_back(out / (stem + ".png"));
#endif
  };

  // PointMass: eight "skills", each a fixed heading plus noise, two rollouts each, in a box
  // with walls — what a DADS skill plot looks like.
  roel::envs::PointMassEncoding enc;
  enc.box_size = 2.0;
  enc.walls = {{roel::envs::PointMassWall::Orientation::vertical, 0.45, -0.2, 0.8},
               {roel::envs::PointMassWall::Orientation::horizontal, -0.4, -0.9, -0.1},
               {roel::envs::PointMassWall::Orientation::horizontal, 0.5, -0.6, 0.2}};
  enc.goal = {0.7, -0.7, 0.15};
  roel::envs::PointMass env(enc, 0, {.episode_steps = 60, .max_step_distance = 0.03});
  roel::Rng rng(5);
  std::vector<std::vector<Point>> paths;
  std::vector<int> skills;
  for (int skill = 0; skill < 8; ++skill)
    for (int rollout = 0; rollout < 2; ++rollout) {
      env.reset(rng);
      std::vector<Point> path{render::to_point(env.observation())};
      const double heading = 2 * 3.14159265358979 * skill / 8;
      for (bool done = false; !done;) {
        const Eigen::Vector2f action(static_cast<float>(std::cos(heading) + 0.4 * rng.normal()),
                                     static_cast<float>(std::sin(heading) + 0.4 * rng.normal()));
        const auto result = env.step(action);
        path.push_back(render::to_point(env.observation()));
        done = result.terminated || result.truncated;
      }
      paths.push_back(std::move(path));
      skills.push_back(skill);
    }
  save(render::point_mass_frame(enc, paths, skills, 480), "point_mass_skills");

  // Box2D: a box and a ball dropped on a bumpy chain, lidar-like rays from the box; a
  // filmstrip of six moments and an overlay of the whole fall.
  SmallWorld scene({-0.9f, 4.0f}, 0.4f);
  scene.add_ball({2.5f, 5.0f}, 0.4f);
  scene.box->SetAngularVelocity(2.0f);
  scene.box->SetLinearVelocity({2.0f, 0.0f});
  const render::Viewport view{{-5.2, -1.2, 10.2, 6.0}, 640, 300};
  auto snapshot = [&](bool with_ground) {
    Frame frame;
    frame.viewport = view;
    frame.background = Color::rgb(0xf4, 0xf7, 0xfb);
    if (with_ground) {
      render::append_world(frame, scene.world, render::skill_color(0), Color::rgb(0x66, 0x66, 0x66));
    } else {
      for (const b2Body* body = scene.world.GetBodyList(); body; body = body->GetNext())
        if (body->GetType() != b2_staticBody)
          render::append_body(frame, *body, render::skill_color(0), render::skill_color(0).darker());
    }
    std::vector<b2Vec2> hits;
    const b2Vec2 origin = scene.box->GetPosition();
    for (int i = 0; i < 10; ++i) {
      NearestHit hit;
      const b2Vec2 end = origin + (160.0f / 30.0f) * b2Vec2(std::sin(1.5f * i / 10), -std::cos(1.5f * i / 10));
      scene.world.RayCast(&hit, origin, end);
      hits.push_back(hit.fraction < 1.0f ? hit.point : end);
    }
    render::append_rays(frame, origin, hits, Color::rgb(0xd6, 0x27, 0x28, 0.7f));
    return frame;
  };
  save(snapshot(true), "box2d_scene");
  std::vector<Frame> strip, moving, animation;
  for (int step = 0; step <= 150; ++step) {
    if (step % 30 == 0) {
      Frame f = snapshot(true);
      f.viewport.width_px = 320;
      f.viewport.height_px = 150;
      f.shapes.push_back(render::Text{{-5.0, 5.4}, "t = " + std::to_string(step) + " steps", render::black, 13.0f});
      strip.push_back(std::move(f));
    }
    if (step % 15 == 0) moving.push_back(snapshot(false));
    if (step % 3 == 0) animation.push_back(snapshot(true));
    scene.world.Step(1.0f / 50.0f, 8, 3);
  }
  save(render::tile(strip, 3, 6), "box2d_filmstrip");
  Frame ground;
  ground.viewport = view;
  ground.background = Color::rgb(0xf4, 0xf7, 0xfb);
  for (const b2Body* body = scene.world.GetBodyList(); body; body = body->GetNext())
    if (body->GetType() == b2_staticBody)
      render::append_body(ground, *body, Color::rgb(0x66, 0x66, 0x66), Color::rgb(0x33, 0x33, 0x33), 2.0f);
  for (auto& f : moving)  // rays only on the newest pose, or the overlay is a thicket of lines
    if (&f != &moving.back())
      std::erase_if(f.shapes, [](const render::Shape& s) { return std::holds_alternative<render::Segment>(s); });
  save(render::overlay(ground, moving, 0.15f), "box2d_overlay");
  // BipedalWalker: a random-action episode on a rough, pitted, stumped terrain — a filmstrip
  // following the walker, the poses overlaid on the course, and a GIF.
  roel::envs::BipedalWalker::Options short_episode;
  short_episode.episode_steps = 400;
  roel::envs::BipedalWalker walker(rough_pitted_stumped(), 11, short_episode);
  roel::Rng walker_rng(2), actions(3);
  walker.reset(walker_rng);
  std::vector<Frame> panels, poses, clip;
  const Color skill = render::skill_color(0);
  for (int step = 0;; ++step) {
    if (step % 5 == 0) {
      Frame f = render::walker_frame(walker, skill, 300, 200, 9.0);
      f.shapes.push_back(render::Text{{f.viewport.world.x_min + 0.2, f.viewport.world.y_max - 0.6},
                                      "step " + std::to_string(step),
                                      render::black,
                                      13.0f});
      panels.push_back(std::move(f));
    }
    if (step % 10 == 0) {
      Frame f;
      render::append_walker(f, walker, skill, false);
      poses.push_back(std::move(f));
    }
    if (step % 4 == 0) clip.push_back(render::walker_frame(walker, skill, 480, 320, 12.0));
    Eigen::Vector4f action;
    for (int k = 0; k < 4; ++k) action[k] = static_cast<float>(actions.uniform(-1.0, 1.0));
    const auto result = walker.step(action);
    if (result.terminated || result.truncated) break;
  }
  std::vector<Frame> strip_panels;  // eight moments spread over the whole episode
  for (std::size_t i = 0; i < 8; ++i) strip_panels.push_back(panels[i * (panels.size() - 1) / 7]);
  save(render::tile(strip_panels, 4, 4), "walker_filmstrip");
  Frame course;
  course.viewport = {{0.0, 0.5, 24.0, 8.5}, 900, 300};
  course.background = render::WalkerPalette{}.sky;
  render::append_walker_terrain(course, walker.terrain());
  save(render::overlay(course, poses, 0.15f), "walker_overlay");
  const auto whole = render::walker_course_viewport(walker.terrain(), 1800, 160);
  Frame overview;
  overview.viewport = whole;
  overview.background = render::WalkerPalette{}.sky;
  render::append_walker_terrain(overview, walker.terrain());
  save(overview, "walker_course");
#ifdef ROEL_HAVE_CAIRO
  if (render::ffmpeg_available()) {
    render::write_gif(animation, out / "box2d_fall.gif", 17.0);
    written.push_back(out / "box2d_fall.gif");
    render::write_gif(clip, out / "walker_random.gif", 12.5);
    written.push_back(out / "walker_random.gif");
  }
#endif
  for (const auto& path : written) {
    INFO(path.string());
    CHECK(fs::file_size(path) > 500);
  }
}
