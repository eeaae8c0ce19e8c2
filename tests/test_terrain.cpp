// POET's terrain encoding (validation, JSON, names, distance, mutation) and terrain generation
// (obstacle types and sizes from the encoding's ranges, determinism in the seed).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include <roel/concepts.hpp>
#include <roel/envs/terrain_encoding.hpp>
#include <roel/envs/terrain_generation.hpp>

#include "support/error_message.hpp"

using roel::Rng;
using roel::envs::ObstacleKind;
using roel::envs::Terrain;
using roel::envs::TerrainEncoding;
using roel::envs::TerrainMutation;
using roel::envs::TerrainRange;
using roel::testing::error_message;
namespace walker = roel::envs::walker;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// True when x is a multiple of 0.1 up to rounding (POET rounds every mutated value to 0.1).
bool on_tenth_grid(double x) { return std::abs(x * 10.0 - std::round(x * 10.0)) < 1e-9; }

int count_kind(const Terrain& t, ObstacleKind kind) {
  return static_cast<int>(
      std::count_if(t.placements.begin(), t.placements.end(), [kind](const auto& p) { return p.kind == kind; }));
}

TerrainEncoding pits_only(double low, double high) {
  TerrainEncoding e;
  e.pit_gap = {low, high};
  return e;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Encoding

TEST_CASE("TerrainEncoding models the Encoding concept") { CHECK(roel::Encoding<TerrainEncoding>); }

TEST_CASE("the all-zero encoding is flat and configures no obstacle type") {
  const TerrainEncoding flat = TerrainEncoding::flat();
  CHECK(flat.ground_roughness == 0.0);
  CHECK_FALSE(flat.has_pits());
  CHECK_FALSE(flat.has_stumps());
  CHECK_FALSE(flat.has_stairs());
  CHECK(flat == TerrainEncoding{});
}

TEST_CASE("the factory encodings are valid and configure what they say") {
  CHECK(TerrainEncoding::normal().ground_roughness == 1.0);
  const TerrainEncoding hardcore = TerrainEncoding::hardcore();
  CHECK(hardcore.has_pits());
  CHECK(hardcore.has_stumps());
  CHECK(hardcore.has_stairs());
  const TerrainEncoding test = TerrainEncoding::out_of_sample_test();
  CHECK(test.ground_roughness == 5.0);
  CHECK(test.pit_gap == TerrainRange{0.5, 0.5});
  CHECK_FALSE(test.has_stumps());
  CHECK_FALSE(test.has_stairs());
  for (const auto& e : {TerrainEncoding::flat(), TerrainEncoding::normal(), hardcore, test})
    CHECK_NOTHROW(e.validate());
}

TEST_CASE("validation refuses a negative roughness, naming key and value") {
  TerrainEncoding e;
  e.ground_roughness = -0.5;
  const std::string message = error_message([&] { e.validate(); });
  CHECK(contains(message, "ground_roughness"));
  CHECK(contains(message, "-0.5"));
  CHECK(contains(message, "[0, 10]"));
}

TEST_CASE("validation refuses a range with low above high") {
  const TerrainEncoding e = pits_only(1.2, 0.4);
  const std::string message = error_message([&] { e.validate(); });
  CHECK(contains(message, "pit_gap"));
  CHECK(contains(message, "[1.2, 0.4]"));
  CHECK(contains(message, "low <= high"));
}

TEST_CASE("validation refuses NaN in any field") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  TerrainEncoding a;
  a.ground_roughness = nan;
  CHECK(contains(error_message([&] { a.validate(); }), "ground_roughness"));
  TerrainEncoding b = TerrainEncoding::hardcore();
  b.stump_height.high = nan;
  CHECK(contains(error_message([&] { b.validate(); }), "stump_height"));
}

TEST_CASE("validation refuses values beyond POET's maxima") {
  TerrainEncoding rough;
  rough.ground_roughness = 10.5;
  CHECK(contains(error_message([&] { rough.validate(); }), "ground_roughness"));
  CHECK(contains(error_message([] { pits_only(0.0, 8.4).validate(); }), "pit_gap"));
  TerrainEncoding stairs = TerrainEncoding::hardcore();
  stairs.stair_steps = {1.0, 10.0};
  CHECK(contains(error_message([&] { stairs.validate(); }), "stair_steps"));
}

TEST_CASE("validation refuses fractional integer ranges") {
  TerrainEncoding e = TerrainEncoding::hardcore();
  e.stump_width = {1.0, 2.5};
  const std::string message = error_message([&] { e.validate(); });
  CHECK(contains(message, "stump_width"));
  CHECK(contains(message, "integers"));
}

TEST_CASE("validation refuses an obstacle type that is only partly configured") {
  TerrainEncoding e;
  e.stump_height = {0.0, 0.4};  // POET needs stump_width and stump_float too
  const std::string message = error_message([&] { e.validate(); });
  CHECK(contains(message, "stump_width"));
  CHECK(contains(message, "stump_height"));
}

TEST_CASE("validation refuses zero-width stumps, which would never end") {
  TerrainEncoding e = TerrainEncoding::hardcore();
  e.stump_width = {0.0, 2.0};
  CHECK(contains(error_message([&] { e.validate(); }), "low >= 1"));
}

TEST_CASE("JSON round trip preserves every field") {
  Rng rng(5);
  std::vector<TerrainEncoding> encodings{TerrainEncoding::flat(), TerrainEncoding::hardcore(),
                                         TerrainEncoding::out_of_sample_test()};
  TerrainEncoding e = TerrainEncoding::normal();
  for (int i = 0; i < 20; ++i) encodings.push_back(e = e.mutate(rng, {true, true, true, true}));
  for (const TerrainEncoding& original : encodings) {
    const TerrainEncoding copy = TerrainEncoding::from_json(original.to_json());
    CHECK(copy == original);
    CHECK(copy.name() == original.name());
  }
}

TEST_CASE("JSON uses POET's key names and accepts POET's empty lists as absent") {
  const auto j = nlohmann::json::parse(TerrainEncoding::out_of_sample_test().to_json());
  CHECK(j.at("ground_roughness").get<double>() == 5.0);
  CHECK(j.at("pit_gap") == nlohmann::json::array({0.5, 0.5}));
  const TerrainEncoding poet = TerrainEncoding::from_json(
      R"({"name": "r1.2.p0_0.8", "ground_roughness": 1.2, "pit_gap": [0, 0.8],
          "stump_width": [], "stump_height": [], "stump_float": [],
          "stair_height": [], "stair_width": [], "stair_steps": []})");
  CHECK(poet.ground_roughness == 1.2);
  CHECK(poet.pit_gap == TerrainRange{0.0, 0.8});
  CHECK_FALSE(poet.has_stumps());
}

TEST_CASE("from_json refuses unknown keys, malformed ranges and invalid values") {
  CHECK(contains(error_message([] { TerrainEncoding::from_json(R"({"pit_gaps": [0, 1]})"); }), "pit_gaps"));
  CHECK(contains(error_message([] { TerrainEncoding::from_json(R"({"pit_gap": [0, 1, 2]})"); }), "[low, high]"));
  CHECK(contains(error_message([] { TerrainEncoding::from_json(R"({"pit_gap": ["a", 1]})"); }), "a number"));
  CHECK(contains(error_message([] { TerrainEncoding::from_json(R"({"ground_roughness": -1})"); }), "ground_roughness"));
  CHECK(contains(error_message([] { TerrainEncoding::from_json("{not json"); }), "invalid JSON"));
}

TEST_CASE("names are readable, equal for equal encodings and different for different ones") {
  CHECK(TerrainEncoding::flat().name() == "r0");
  CHECK(TerrainEncoding::normal().name() == "r1");
  CHECK(TerrainEncoding::out_of_sample_test().name() == "r5.p0.5_0.5");
  CHECK(TerrainEncoding::hardcore().name() == "r1.p2_3.b1_3_1_2_0_1.s1_1_4_5_3_5");

  Rng rng(17);
  std::set<std::string> names;
  std::vector<TerrainEncoding> seen;
  TerrainEncoding e = TerrainEncoding::flat();
  for (int i = 0; i < 200; ++i) {
    e = e.mutate(rng, {true, true, true, true});
    const bool new_encoding = std::find(seen.begin(), seen.end(), e) == seen.end();
    const bool new_name = names.insert(e.name()).second;
    CHECK(new_encoding == new_name);
    if (new_encoding) seen.push_back(e);
  }
}

TEST_CASE("distance is POET's Euclidean distance on roughness, pit gap and stump height") {
  CHECK(distance(TerrainEncoding::flat(), TerrainEncoding::out_of_sample_test()) ==
        doctest::Approx(std::sqrt(25.0 + 0.25 + 0.25)));
  TerrainEncoding a = TerrainEncoding::hardcore();
  TerrainEncoding b = a;
  b.stump_height = {0.0, 4.0};
  CHECK(distance(a, b) == doctest::Approx(std::sqrt(1.0 + 4.0)));
  CHECK(distance(a, a) == 0.0);
}

TEST_CASE("distance ignores stump width, stump float and stairs, as POET's does") {
  TerrainEncoding a = TerrainEncoding::hardcore();
  TerrainEncoding b = a;
  b.stump_width = {2.0, 4.0};
  b.stump_float = {0.0, 3.0};
  b.stair_height = {0.0, 0.4};
  CHECK(distance(a, b) == 0.0);
}

// ---------------------------------------------------------------------------------------------
// Mutation

TEST_CASE("mutated children differ from their parent") {
  Rng rng(1);
  TerrainEncoding parent = TerrainEncoding::flat();
  for (int i = 0; i < 500; ++i) {
    const TerrainEncoding child = parent.mutate(rng);
    CHECK_FALSE(child == parent);
    parent = child;
  }
}

TEST_CASE("mutated children stay within POET's bounds") {
  Rng rng(2);
  TerrainEncoding e = TerrainEncoding::flat();
  for (int i = 0; i < 2000; ++i) {
    e = e.mutate(rng, {true, true, true, true});
    CHECK_NOTHROW(e.validate());
    CHECK(e.ground_roughness >= 0.0);
    CHECK(e.ground_roughness <= 10.0);
    CHECK(on_tenth_grid(e.ground_roughness));
    CHECK(e.pit_gap.low >= 0.0);
    CHECK(e.pit_gap.high >= 0.8);
    CHECK(e.pit_gap.high <= 8.0);
    CHECK(e.pit_gap.low <= e.pit_gap.high);
    CHECK(e.stump_height.high >= 0.4);
    CHECK(e.stump_height.high <= 5.0);
    CHECK(e.stump_width == TerrainRange{1.0, 2.0});
    CHECK(e.stump_float == TerrainRange{0.0, 1.0});
    CHECK(e.stair_width == TerrainRange{4.0, 5.0});
    CHECK(e.stair_steps == TerrainRange{1.0, 2.0});
    CHECK(e.stair_height.high <= 5.0);
    CHECK(on_tenth_grid(e.pit_gap.low));
    CHECK(on_tenth_grid(e.stump_height.high));
  }
}

TEST_CASE("an absent obstacle type starts at POET's default ranges") {
  Rng rng(3);
  const TerrainEncoding pit = TerrainEncoding::flat().mutate(rng, {false, true, false, false});
  CHECK(pit.pit_gap == TerrainRange{0.0, 0.8});
  const TerrainEncoding stump = TerrainEncoding::flat().mutate(rng, {false, false, true, false});
  CHECK(stump.stump_width == TerrainRange{1.0, 2.0});
  CHECK(stump.stump_height == TerrainRange{0.0, 0.4});
  CHECK(stump.stump_float == TerrainRange{0.0, 1.0});
  const TerrainEncoding stair = TerrainEncoding::flat().mutate(rng, {false, false, false, true});
  CHECK(stair.stair_steps == TerrainRange{1.0, 2.0});
  CHECK(stair.stair_height == TerrainRange{0.0, 0.4});
  CHECK(stair.stair_width == TerrainRange{4.0, 5.0});
}

TEST_CASE("a configured range moves each bound by POET's increment, at least one of them") {
  Rng rng(4);
  const TerrainEncoding parent = pits_only(0.4, 1.2);
  std::set<std::pair<double, double>> moves;
  for (int i = 0; i < 300; ++i) {
    const TerrainEncoding child = parent.mutate(rng, {false, true, false, false});
    const double dl = child.pit_gap.low - parent.pit_gap.low;
    const double dh = child.pit_gap.high - parent.pit_gap.high;
    for (double d : {dl, dh}) {
      const bool step = std::abs(d) < 1e-9 || std::abs(std::abs(d) - 0.4) < 1e-9;
      CHECK(step);
    }
    CHECK(std::abs(dl) + std::abs(dh) > 0.1);
    moves.insert({std::round(dl * 10), std::round(dh * 10)});
  }
  // From [0.4, 1.2] every one of the 8 moves keeps the bounds valid, and all are drawn.
  CHECK(moves.size() == 8);
}

TEST_CASE("roughness mutation adds U(-0.6, 0.6) rounded to 0.1 and clips at 0") {
  Rng rng(6);
  TerrainEncoding parent;
  parent.ground_roughness = 3.0;
  double lowest = 10.0, highest = 0.0;
  for (int i = 0; i < 500; ++i) {
    const double r = parent.mutate(rng, {true, false, false, false}).ground_roughness;
    CHECK(on_tenth_grid(r));
    CHECK(std::abs(r - 3.0) <= 0.6 + 1e-9);
    lowest = std::min(lowest, r);
    highest = std::max(highest, r);
  }
  CHECK(lowest == doctest::Approx(2.4));
  CHECK(highest == doctest::Approx(3.6));
  for (int i = 0; i < 100; ++i)
    CHECK(TerrainEncoding::flat().mutate(rng, {true, false, false, false}).ground_roughness >= 0.0);
}

TEST_CASE("mutation is deterministic in the rng stream") {
  Rng a(99), b(99);
  TerrainEncoding x = TerrainEncoding::flat(), y = TerrainEncoding::flat();
  for (int i = 0; i < 50; ++i) {
    x = x.mutate(a);
    y = y.mutate(b);
    CHECK(x == y);
  }
}

TEST_CASE("mutation with no category enabled is refused") {
  Rng rng(0);
  CHECK_THROWS_WITH_AS(TerrainEncoding::flat().mutate(rng, {false, false, false, false}),
                       doctest::Contains("no mutation category enabled"), roel::Error);
}

// ---------------------------------------------------------------------------------------------
// Generation

TEST_CASE("the flat encoding generates level ground at TERRAIN_HEIGHT and no obstacles") {
  const Terrain t = roel::envs::generate_terrain(TerrainEncoding::flat(), 12);
  REQUIRE(t.ground.size() == static_cast<std::size_t>(walker::terrain_length));
  for (std::size_t i = 0; i < t.ground.size(); ++i) {
    CHECK(t.ground[i].y == walker::terrain_height);
    CHECK(t.ground[i].x == doctest::Approx(static_cast<double>(i) * walker::terrain_step));
  }
  CHECK(t.polygons.empty());
  CHECK(t.placements.empty());
}

TEST_CASE("roughness 1 is gym's grass: a flat start pad, then bumps, no obstacles") {
  const Terrain t = roel::envs::generate_terrain(TerrainEncoding::normal(), 12);
  for (int i = 0; i <= walker::terrain_startpad; ++i)
    CHECK(t.ground[static_cast<std::size_t>(i)].y == walker::terrain_height);
  double max_deviation = 0.0;
  for (const auto& p : t.ground) max_deviation = std::max(max_deviation, std::abs(p.y - walker::terrain_height));
  CHECK(max_deviation > 0.05);
  CHECK(max_deviation < 2.0);
  CHECK(t.polygons.empty());
}

TEST_CASE("higher roughness makes the ground rise and fall more") {
  double spread1 = 0.0, spread5 = 0.0;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    TerrainEncoding e;
    e.ground_roughness = 1.0;
    for (const auto& p : roel::envs::generate_terrain(e, seed).ground)
      spread1 += std::abs(p.y - walker::terrain_height);
    e.ground_roughness = 5.0;
    for (const auto& p : roel::envs::generate_terrain(e, seed).ground)
      spread5 += std::abs(p.y - walker::terrain_height);
  }
  CHECK(spread5 > 2.0 * spread1);
}

TEST_CASE("pits are 1 + U(pit_gap) steps wide and 4 steps deep, and nothing else appears") {
  const TerrainEncoding e = pits_only(0.5, 2.0);
  double narrowest = 10.0, widest = 0.0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Terrain t = roel::envs::generate_terrain(e, seed);
    REQUIRE(!t.placements.empty());
    CHECK(t.polygons.size() == 2 * t.placements.size());
    for (std::size_t k = 0; k < t.placements.size(); ++k) {
      const auto& p = t.placements[k];
      CHECK(p.kind == ObstacleKind::pit);
      CHECK(p.gap >= 1.5);
      CHECK(p.gap <= 3.0);
      narrowest = std::min(narrowest, p.gap);
      widest = std::max(widest, p.gap);
      const auto& near_wall = t.polygons[2 * k].vertices;
      const auto& far_wall = t.polygons[2 * k + 1].vertices;
      CHECK(far_wall[0].x - near_wall[0].x == doctest::Approx(p.gap * walker::terrain_step));
      CHECK(near_wall[0].y - near_wall[3].y == doctest::Approx(4 * walker::terrain_step));
      // The ground inside the pit is 4 steps below its rim.
      const double rim = t.ground[static_cast<std::size_t>(p.ground_index)].y;
      CHECK(t.ground[static_cast<std::size_t>(p.ground_index + 1)].y ==
            doctest::Approx(rim - 4 * walker::terrain_step));
    }
  }
  CHECK(narrowest < 1.8);
  CHECK(widest > 2.7);
}

TEST_CASE("stumps take randint widths and floats and U heights from their ranges") {
  TerrainEncoding e;
  e.stump_width = {1.0, 3.0};   // randint: 1 or 2
  e.stump_height = {0.5, 1.5};  // U(0.5, 1.5)
  e.stump_float = {0.0, 2.0};   // randint: 0 or 1
  std::set<double> widths, floats;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Terrain t = roel::envs::generate_terrain(e, seed);
    REQUIRE(!t.placements.empty());
    CHECK(t.polygons.size() == t.placements.size());
    for (std::size_t k = 0; k < t.placements.size(); ++k) {
      const auto& p = t.placements[k];
      CHECK(p.kind == ObstacleKind::stump);
      CHECK(p.height >= 0.5);
      CHECK(p.height <= 1.5);
      widths.insert(p.width);
      floats.insert(p.float_height);
      const auto& v = t.polygons[k].vertices;
      const double ground = t.ground[static_cast<std::size_t>(p.ground_index)].y;
      CHECK(v[1].x - v[0].x == doctest::Approx(p.width * walker::terrain_step));
      CHECK(v[0].y - ground == doctest::Approx(p.float_height * walker::terrain_step));
      CHECK(v[2].y - v[1].y == doctest::Approx(p.height * walker::terrain_step));
    }
  }
  CHECK(widths == std::set<double>{1.0, 2.0});
  CHECK(floats == std::set<double>{0.0, 1.0});
}

TEST_CASE("stairs take their height, width, count and a random direction from their ranges") {
  TerrainEncoding e;
  e.stair_height = {0.5, 1.0};
  e.stair_width = {3.0, 5.0};  // randint: 3 or 4
  e.stair_steps = {2.0, 4.0};  // randint: 2 or 3
  std::set<double> widths;
  std::set<int> steps, slopes;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Terrain t = roel::envs::generate_terrain(e, seed);
    REQUIRE(!t.placements.empty());
    std::size_t polygons = 0;
    for (const auto& p : t.placements) {
      CHECK(p.kind == ObstacleKind::stairs);
      CHECK(p.height >= 0.5);
      CHECK(p.height <= 1.0);
      widths.insert(p.width);
      steps.insert(p.steps);
      slopes.insert(p.slope);
      // Each stair's top follows the direction: stair s is s·height·slope steps above the first.
      for (int s = 0; s < p.steps; ++s) {
        const auto& v = t.polygons[polygons + static_cast<std::size_t>(s)].vertices;
        const auto& first = t.polygons[polygons].vertices;
        CHECK(v[0].y - first[0].y == doctest::Approx(s * p.height * p.slope * walker::terrain_step));
        CHECK(v[1].x - v[0].x == doctest::Approx(p.width * walker::terrain_step));
      }
      polygons += static_cast<std::size_t>(p.steps);
    }
    CHECK(polygons == t.polygons.size());
  }
  CHECK(widths == std::set<double>{3.0, 4.0});
  CHECK(steps == std::set<int>{2, 3});
  CHECK(slopes == std::set<int>{-1, 1});
}

TEST_CASE("every configured obstacle type appears and unconfigured types never do") {
  int pits = 0, stumps = 0, stairs = 0;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const Terrain t = roel::envs::generate_terrain(TerrainEncoding::hardcore(), seed);
    pits += count_kind(t, ObstacleKind::pit);
    stumps += count_kind(t, ObstacleKind::stump);
    stairs += count_kind(t, ObstacleKind::stairs);
    const Terrain p = roel::envs::generate_terrain(TerrainEncoding::out_of_sample_test(), seed);
    CHECK(count_kind(p, ObstacleKind::pit) > 0);
    CHECK(count_kind(p, ObstacleKind::stump) == 0);
    CHECK(count_kind(p, ObstacleKind::stairs) == 0);
  }
  CHECK(pits > 0);
  CHECK(stumps > 0);
  CHECK(stairs > 0);
}

TEST_CASE("the first obstacle comes right after the 20-step start pad") {
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    const Terrain t = roel::envs::generate_terrain(TerrainEncoding::hardcore(), seed);
    REQUIRE(!t.placements.empty());
    CHECK(t.placements.front().ground_index == walker::terrain_startpad);
  }
}

TEST_CASE("obstacles are separated by grass runs of 5 to 9 steps") {
  TerrainEncoding e;
  e.stump_width = {1.0, 2.0};  // 1-step stumps: the obstacle occupies exactly one step
  e.stump_height = {1.0, 1.0};
  e.stump_float = {0.0, 1.0};
  std::set<int> gaps;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const Terrain t = roel::envs::generate_terrain(e, seed);
    for (std::size_t k = 1; k < t.placements.size(); ++k)
      gaps.insert(t.placements[k].ground_index - t.placements[k - 1].ground_index - 1);
  }
  CHECK(gaps == std::set<int>{5, 6, 7, 8, 9});
}

TEST_CASE("the same seed gives the same terrain and different seeds differ") {
  const TerrainEncoding e = TerrainEncoding::hardcore();
  const Terrain a = roel::envs::generate_terrain(e, 42);
  const Terrain b = roel::envs::generate_terrain(e, 42);
  const Terrain c = roel::envs::generate_terrain(e, 43);
  CHECK(a.ground == b.ground);
  CHECK(a.polygons == b.polygons);
  CHECK(a.placements == b.placements);
  CHECK_FALSE(a.ground == c.ground);
  const Terrain n1 = roel::envs::generate_terrain(TerrainEncoding::normal(), 1);
  const Terrain n2 = roel::envs::generate_terrain(TerrainEncoding::normal(), 2);
  CHECK_FALSE(n1.ground == n2.ground);
}

TEST_CASE("generation refuses an invalid encoding") {
  CHECK_THROWS_WITH_AS(roel::envs::generate_terrain(pits_only(2.0, 1.0), 0), doctest::Contains("pit_gap"), roel::Error);
}

TEST_CASE("polygons too thin for Box2D are left out, the ground still follows them") {
  TerrainEncoding e;
  e.stair_height = {0.0, 0.0001};  // far below b2_linearSlop
  e.stair_width = {4.0, 5.0};
  e.stair_steps = {1.0, 2.0};
  const Terrain t = roel::envs::generate_terrain(e, 3);
  CHECK(!t.placements.empty());
  CHECK(t.polygons.empty());
}

TEST_CASE("a hand-built terrain with non-increasing x is refused") {
  Terrain t = roel::envs::generate_terrain(TerrainEncoding::flat(), 0);
  CHECK_NOTHROW(t.validate());
  t.ground[5].x = t.ground[4].x;
  CHECK(contains(error_message([&] { t.validate(); }), "ground[5].x"));
}

TEST_CASE("mutation bounds: roughness stops at max_ground_roughness, POET's 10 by default") {
  roel::envs::TerrainEncoding start;
  start.ground_roughness = 0.8;
  roel::envs::TerrainMutation bounded;
  bounded.max_ground_roughness = 1.0;
  roel::Rng rng(11);
  double highest_bounded = 0.0, highest_default = 0.0;
  for (int i = 0; i < 400; ++i) {
    highest_bounded = std::max(highest_bounded, start.mutate(rng, bounded).ground_roughness);
    highest_default = std::max(highest_default, start.mutate(rng).ground_roughness);
  }
  CHECK(highest_bounded == 1.0);  // reached, never passed
  CHECK(highest_default > 1.0);   // 0.8 + U(-0.6, 0.6) passes 1 often without the bound
  // A walk of 200 generations never leaves [0, 1].
  roel::envs::TerrainEncoding e;
  for (int i = 0; i < 200; ++i) {
    e = e.mutate(rng, bounded);
    REQUIRE(e.ground_roughness <= 1.0);
    REQUIRE(e.pit_gap.high <= bounded.max_pit_gap);
  }
  // From the flat start, a pit-gap bound of 1.2 holds the gaps' upper end at 1.2 and reaches it.
  bounded.max_pit_gap = 1.2;
  roel::envs::TerrainEncoding f;
  double widest = 0.0;
  for (int i = 0; i < 200; ++i) {
    f = f.mutate(rng, bounded);
    REQUIRE(f.pit_gap.high <= 1.2 + 1e-9);
    widest = std::max(widest, f.pit_gap.high);
  }
  CHECK(widest == doctest::Approx(1.2));
}

TEST_CASE("mutation bounds are validated and read back from JSON, naming the key") {
  roel::envs::TerrainMutation m;
  m.max_ground_roughness = 11.0;
  CHECK_THROWS_WITH_AS(m.validate("t"), doctest::Contains("max_ground_roughness"), roel::Error);
  m.max_ground_roughness = 1.0;
  CHECK(roel::envs::TerrainMutation::from_json(m.to_json(), "t") == m);
  CHECK_THROWS_WITH_AS(roel::envs::TerrainMutation::from_json({{"max_roughness", 1.0}}, "cfg.json"),
                       doctest::Contains("max_roughness"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::envs::TerrainMutation::from_json({{"max_pit_gap", "big"}}, "cfg.json"),
                       doctest::Contains("a number"), roel::Error);
}
