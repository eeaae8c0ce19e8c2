#pragma once
/// POET's environment encoding (EE) for the BipedalWalker: the numbers a terrain is generated
/// from, which POET mutates, compares and names.
///
/// Fields and semantics follow uber-research/poet's `Env_config` and `Reproducer`:
/// - `ground_roughness` scales the grass noise (`y += roughness · velocity`): 0 is perfectly
///   flat ground, 1 is gym's BipedalWalker-v3 grass.
/// - Every obstacle parameter is a [low, high] range; a value is drawn from it each time an
///   obstacle is placed. Continuous fields (pit_gap, stump_height, stair_height) draw
///   U(low, high); integer fields (stump_width, stump_float, stair_width, stair_steps) draw
///   numpy's `randint(low, high)`, i.e. an integer in [low, high) — so POET's stump_width [1, 2]
///   always gives 1-step stumps. A degenerate integer range [n, n] gives n (numpy would raise).
/// - POET marks an obstacle type absent with an empty list; here that is the range [0, 0].
///   A type is *configured* when its ranges are not [0, 0] — pits: pit_gap; stumps: stump_width,
///   stump_height and stump_float all; stairs: stair_height, stair_width and stair_steps all
///   (POET's `if a and b and c`). A type with some ranges set and others [0, 0] is refused.
/// - So the all-zero encoding (`flat()`) is POET's and ROEL's starting environment ("the default
///   EC ... sets all the EE variables to zero", paper B.3): the plain walker on flat ground.
///   Gym's BipedalWalker-v3 is `normal()` (roughness 1) and gym's hardcore is `hardcore()`.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/json.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/settings.hpp"

namespace roel::envs {

/// A [low, high] range of one terrain parameter (POET's two-element lists). [0, 0] means
/// "not configured" (POET's empty list).
struct TerrainRange {
  double low = 0.0;
  double high = 0.0;

  /// POET's truthiness of the list: any non-zero bound.
  bool configured() const noexcept { return low != 0.0 || high != 0.0; }
  friend bool operator==(const TerrainRange&, const TerrainRange&) = default;
};

}  // namespace roel::envs

/// A range as a setting: [low, high], or POET's empty list [] for [0, 0]; −0 reads as 0 (one
/// encoding, one name).
template <>
struct roel::SettingCodec<roel::envs::TerrainRange> {
  static nlohmann::json to_json(const envs::TerrainRange& r) { return nlohmann::json::array({r.low, r.high}); }
  static envs::TerrainRange from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_array() || (v.size() != 0 && v.size() != 2))
      throw Error::invalid(where, key, v.dump(), "[low, high] or []");
    if (v.empty()) return {};
    const auto number = [&](const nlohmann::json& x) {
      const double d = SettingCodec<double>::from_json(x, where, key);
      return d == 0.0 ? 0.0 : d;
    };
    return {number(v[0]), number(v[1])};
  }
};

namespace roel::envs {

/// Which parts of the encoding `TerrainEncoding::mutate` changes: POET's `--envs` categories.
/// The defaults are POET's run scripts (`--envs stump pit roughness`) and ROEL's training
/// setup (stairs "are not used during training", paper B.3).
struct TerrainMutation {
  bool roughness = true;
  bool pit = true;
  bool stump = true;
  bool stair = false;
  /// Upper bounds a mutation may reach (POET's: roughness 10, pit gap 8, stump and stair
  /// height 5). The paper's ROEL "sees a max of 1.0" roughness in training (B.3): its
  /// configuration bounds roughness at 1.
  double max_ground_roughness = 10.0;
  double max_pit_gap = 8.0;
  double max_stump_height = 5.0;
  double max_stair_height = 5.0;

  static constexpr const char* settings_name = "terrain mutation";
  /// The settings as a table (core/settings.hpp): its JSON and the command's --terrain.* options.
  template <class F>
  static void for_each_setting(F&& f) {
    f("roughness", &TerrainMutation::roughness, "mutate the ground roughness (POET: yes)");
    f("pit", &TerrainMutation::pit, "mutate pits (POET: yes)");
    f("stump", &TerrainMutation::stump, "mutate stumps (POET: yes)");
    f("stair", &TerrainMutation::stair, "mutate stairs too (paper: not used in training)");
    f("max_ground_roughness", &TerrainMutation::max_ground_roughness,
      "highest roughness a mutation reaches (POET: 10; the paper's ROEL saw at most 1)");
    f("max_pit_gap", &TerrainMutation::max_pit_gap, "highest pit-gap bound a mutation reaches (POET: 8)");
    f("max_stump_height", &TerrainMutation::max_stump_height, "highest stump-height bound (POET: 5)");
    f("max_stair_height", &TerrainMutation::max_stair_height, "highest stair-height bound (POET: 5)");
  }
  /// Throws roel::Error naming the bound that lies outside [0, the encoding's maximum].
  void validate(const std::string& where = "TerrainMutation") const;
  nlohmann::json to_json() const { return settings_to_json(*this); }
  static TerrainMutation from_json(const nlohmann::json& j, const std::string& where) {
    return settings_from_json<TerrainMutation>(j, where);
  }
  friend bool operator==(const TerrainMutation&, const TerrainMutation&) = default;
};

/// POET's environment encoding of a BipedalWalker terrain (see the file comment for the
/// semantics of every field). Models `roel::Encoding`.
struct TerrainEncoding {
  double ground_roughness = 0.0;
  TerrainRange pit_gap;       ///< extra pit width in terrain steps: width = 1 + U(pit_gap)
  TerrainRange stump_width;   ///< integer, terrain steps, randint semantics
  TerrainRange stump_height;  ///< terrain steps
  TerrainRange stump_float;   ///< integer, terrain steps above ground, randint semantics
  TerrainRange stair_height;  ///< terrain steps per stair
  TerrainRange stair_width;   ///< integer, terrain steps per stair, randint semantics
  TerrainRange stair_steps;   ///< integer, number of stairs, randint semantics

  // Maxima. POET's: roughness 10, pit_gap 8, stump_height 5, stair_height 5, stair_steps 9.
  // POET never mutates stump_width / stump_float / stair_width (fixed [1,2], [0,1], [4,5]);
  // the 10-step caps on them are roel's, to keep an obstacle shorter than the course.
  static constexpr double max_ground_roughness = 10.0;
  static constexpr double max_pit_gap = 8.0;
  static constexpr double max_stump_width = 10.0;
  static constexpr double max_stump_height = 5.0;
  static constexpr double max_stump_float = 10.0;
  static constexpr double max_stair_height = 5.0;
  static constexpr double max_stair_width = 10.0;
  static constexpr double max_stair_steps = 9.0;

  /// All zero: flat ground, no obstacles — POET's and ROEL's starting environment.
  static TerrainEncoding flat() { return {}; }
  /// Gym's BipedalWalker-v3 (normal): roughness 1, no obstacles.
  static TerrainEncoding normal() {
    TerrainEncoding e;
    e.ground_roughness = 1.0;
    return e;
  }
  /// Gym's BipedalWalkerHardcore-v3 in POET's terms. Exact: roughness 1, stairs of ±1 step,
  /// width 4, 3–4 stairs, grounded stumps of 1–2 steps width. Approximate (the encoding draws
  /// these continuously, gym draws integers): pit width 1 + U(2, 3) ∈ [3, 4] steps for gym's
  /// 3 or 4; stump height U(1, 2) steps for gym's square stumps of side 1 or 2.
  static TerrainEncoding hardcore() {
    TerrainEncoding e;
    e.ground_roughness = 1.0;
    e.pit_gap = {2.0, 3.0};
    e.stump_width = {1.0, 3.0};
    e.stump_height = {1.0, 2.0};
    e.stump_float = {0.0, 1.0};
    e.stair_height = {1.0, 1.0};
    e.stair_width = {4.0, 5.0};
    e.stair_steps = {3.0, 5.0};
    return e;
  }
  /// ROEL's out-of-sample test environment (paper B.3, figure 2): roughness 5, pits
  /// [0.5, 0.5], no stumps, no stairs.
  static TerrainEncoding out_of_sample_test() {
    TerrainEncoding e;
    e.ground_roughness = 5.0;
    e.pit_gap = {0.5, 0.5};
    return e;
  }

  bool has_pits() const noexcept { return pit_gap.configured(); }
  bool has_stumps() const noexcept {
    return stump_width.configured() && stump_height.configured() && stump_float.configured();
  }
  bool has_stairs() const noexcept {
    return stair_height.configured() && stair_width.configured() && stair_steps.configured();
  }

  static constexpr const char* settings_name = "TerrainEncoding";
  /// The fields as a settings table (core/settings.hpp), in POET's key names: the encoding's
  /// JSON and its strict reading.
  template <class F>
  static void for_each_setting(F&& f) {
    f("ground_roughness", &TerrainEncoding::ground_roughness, "grass noise scale (gym's normal walker: 1)");
    f("pit_gap", &TerrainEncoding::pit_gap, "extra pit width in terrain steps");
    f("stump_width", &TerrainEncoding::stump_width, "stump width, integer terrain steps");
    f("stump_height", &TerrainEncoding::stump_height, "stump height in terrain steps");
    f("stump_float", &TerrainEncoding::stump_float, "stump height above ground, integer terrain steps");
    f("stair_height", &TerrainEncoding::stair_height, "terrain steps per stair");
    f("stair_width", &TerrainEncoding::stair_width, "stair width, integer terrain steps");
    f("stair_steps", &TerrainEncoding::stair_steps, "number of stairs, integer");
  }

  /// Throws `roel::Error` naming the key, value and expected range when a field is NaN,
  /// negative, beyond its maximum, has low > high, an integer field is fractional, or an
  /// obstacle type is only partly configured.
  /// `where` names the source in messages.
  void validate() const { validate(settings_name); }
  void validate(std::string_view where) const {
    if (!(ground_roughness >= 0.0 && ground_roughness <= max_ground_roughness))
      throw Error::invalid(where, "ground_roughness", ground_roughness, "a number in [0, 10]");
    const auto check = [&](std::string_view key, const TerrainRange& r, double max, bool integer) {
      const auto shown = format_range(r);
      std::ostringstream expected;
      expected << "[low, high] with 0 <= low <= high <= " << max;
      if (integer) expected << ", both integers";
      if (!(r.low >= 0.0 && r.high >= 0.0 && r.low <= r.high && r.high <= max) ||
          (integer && (std::floor(r.low) != r.low || std::floor(r.high) != r.high)))
        throw Error::invalid(where, key, shown, expected.str());
    };
    check("pit_gap", pit_gap, max_pit_gap, false);
    check("stump_width", stump_width, max_stump_width, true);
    check("stump_height", stump_height, max_stump_height, false);
    check("stump_float", stump_float, max_stump_float, true);
    check("stair_height", stair_height, max_stair_height, false);
    check("stair_width", stair_width, max_stair_width, true);
    check("stair_steps", stair_steps, max_stair_steps, true);

    const auto all_or_none = [&](std::string_view type, std::array<std::string_view, 3> keys,
                                 std::array<const TerrainRange*, 3> ranges) {
      const int set = ranges[0]->configured() + ranges[1]->configured() + ranges[2]->configured();
      if (set == 0 || set == 3) return;
      for (int k = 0; k < 3; ++k)
        if (!ranges[k]->configured())
          throw Error::invalid(where, keys[k], format_range(*ranges[k]),
                               std::string("a non-zero range: ") + std::string(type) + " need all of " +
                                   std::string(keys[0]) + ", " + std::string(keys[1]) + ", " + std::string(keys[2]) +
                                   " set, or all [0, 0] for none");
    };
    all_or_none("stumps", {"stump_width", "stump_height", "stump_float"}, {&stump_width, &stump_height, &stump_float});
    all_or_none("stairs", {"stair_height", "stair_width", "stair_steps"}, {&stair_height, &stair_width, &stair_steps});
    // A 0-step stump never ends (POET's counter skips 0) and a 0-wide stair divides by zero.
    if (has_stumps() && stump_width.low < 1.0)
      throw Error::invalid(where, "stump_width", format_range(stump_width), "low >= 1 when stumps are configured");
    if (has_stairs() && stair_width.low < 1.0)
      throw Error::invalid(where, "stair_width", format_range(stair_width), "low >= 1 when stairs are configured");
    if (has_stairs() && stair_steps.low < 1.0)
      throw Error::invalid(where, "stair_steps", format_range(stair_steps), "low >= 1 when stairs are configured");
  }

  /// A child encoding, as POET's `Reproducer.mutate` makes it, for every enabled category:
  /// - roughness: round(r + U(−0.6, 0.6), 1), clipped to [0, max_ground_roughness] (POET: 10);
  ///   the range bounds below likewise stop at the categories' maxima;
  /// - pit: [0, 0.8] when absent, else each bound moves by −0.4, 0 or +0.4 (one of the valid
  ///   moves, uniformly, staying in [default, 8], low <= high, not both 0);
  /// - stump: stump_width [1, 2] and stump_height [0, 0.4] when absent, else stump_height's
  ///   bounds move by ±0.2 within [default, 5]; stump_float is set to [0, 1];
  /// - stair: stair_steps [1, 2] and stair_height [0, 0.4] when absent, else stair_height's
  ///   bounds move by ±0.2 within [default, 5]; stair_width is set to [4, 5].
  /// The child always differs from the parent: when a draw changes nothing (roughness rounds
  /// back to itself and no range can move) the mutation is drawn again.
  TerrainEncoding mutate(Rng& rng, const TerrainMutation& categories = {}) const {
    if (!categories.roughness && !categories.pit && !categories.stump && !categories.stair)
      throw Error("TerrainEncoding::mutate: no mutation category enabled");
    for (int attempt = 0; attempt < 10000; ++attempt) {
      TerrainEncoding child = *this;
      if (categories.roughness) {
        double r = round_to_tenth(ground_roughness + rng.uniform(-0.6, 0.6));
        if (r > categories.max_ground_roughness) r = categories.max_ground_roughness;
        if (r <= 0.0) r = 0.0;
        child.ground_roughness = r;
      }
      if (categories.pit) child.pit_gap = step_range(rng, pit_gap, {0.0, 0.8}, 0.0, 0.4, categories.max_pit_gap);
      if (categories.stump) {
        if (!has_stumps()) {
          child.stump_width = {1.0, 2.0};
          child.stump_height = {0.0, 0.4};
        } else {
          child.stump_height = step_range(rng, stump_height, {0.0, 0.4}, 0.0, 0.2, categories.max_stump_height);
        }
        child.stump_float = {0.0, 1.0};
      }
      if (categories.stair) {
        if (!has_stairs()) {
          child.stair_steps = {1.0, 2.0};
          child.stair_height = {0.0, 0.4};
        } else {
          child.stair_height = step_range(rng, stair_height, {0.0, 0.4}, 0.0, 0.2, categories.max_stair_height);
        }
        child.stair_width = {4.0, 5.0};
      }
      if (!(child == *this)) return child;
    }
    throw Error("TerrainEncoding::mutate: no mutation changes " + name());
  }

  /// A readable name, equal for equal encodings and different for different ones: "r<roughness>"
  /// then, per configured type, ".p<lo>_<hi>" (pits), ".b<width lo>_<hi>_<height lo>_<hi>_<float
  /// lo>_<hi>" (stumps), ".s<height lo>_<hi>_<width lo>_<hi>_<steps lo>_<hi>" (stairs). Numbers
  /// are printed in their shortest round-trip form, so no two encodings share a name (POET's
  /// names left fields out and collided).
  std::string name() const {
    std::string out(1, 'r');
    out += shortest(ground_roughness);
    const auto add = [&out](const TerrainRange& r) {
      out += shortest(r.low);
      out += '_';
      out += shortest(r.high);
    };
    if (has_pits()) {
      out += ".p";
      add(pit_gap);
    }
    if (has_stumps()) {
      out += ".b";
      add(stump_width);
      out += '_';
      add(stump_height);
      out += '_';
      add(stump_float);
    }
    if (has_stairs()) {
      out += ".s";
      add(stair_height);
      out += '_';
      add(stair_width);
      out += '_';
      add(stair_steps);
    }
    return out;
  }

  /// {"ground_roughness": r, "pit_gap": [lo, hi], ...}: every field, in POET's key names.
  nlohmann::json to_json_object() const { return settings_to_json(*this); }
  std::string to_json() const { return to_json_object().dump(); }

  /// Parses and validates. Missing keys are [0, 0] (absent); `[]` is accepted as [0, 0], as in
  /// POET's saved configs; a "name" key is ignored (it is derived); any other key is an error.
  /// `where` names the source in errors (an encoding inside a file: "config.json (low)").
  static TerrainEncoding from_json_object(const nlohmann::json& j, const std::string& where = settings_name) {
    if (!j.is_object()) throw Error::invalid(where, "<root>", j.dump(), "a JSON object");
    nlohmann::json fields = j;
    fields.erase("name");
    TerrainEncoding e = settings_from_json<TerrainEncoding>(fields, where);
    if (e.ground_roughness == 0.0) e.ground_roughness = 0.0;  // -0 and 0 are one encoding with one name
    return e;
  }
  static TerrainEncoding from_json(const std::string& text) {
    nlohmann::json j;
    try {
      j = parse_json(text, settings_name);
    } catch (const nlohmann::json::exception& error) {  // parse_error, or out_of_range for a number overflow
      throw Error(std::string("TerrainEncoding: invalid JSON: ") + error.what());
    }
    return from_json_object(j);
  }

  friend bool operator==(const TerrainEncoding&, const TerrainEncoding&) = default;

 private:
  /// numpy's np.round(x, 1): x·10 rounded half to even, divided by 10.
  static double round_to_tenth(double x) { return std::nearbyint(x * 10.0) / 10.0; }

  /// POET's `populate_array`: absent → defaults; else one of the moves of each bound by
  /// {+increment, 0, −increment} (rounded to 0.1) that keeps low in [defaults.low, max],
  /// high in [defaults.high, max], low + interval <= high and changes something, uniformly;
  /// unchanged when none is valid.
  static TerrainRange step_range(Rng& rng, const TerrainRange& range, TerrainRange defaults, double interval,
                                 double increment, double max) {
    if (!range.configured()) return defaults;
    std::array<TerrainRange, 8> choices{};

    int count = 0;
    const double changes[3] = {increment, 0.0, -increment};
    for (double change_low : changes) {
      const double low = round_to_tenth(range.low + change_low);
      if (low > max || low < defaults.low) continue;
      for (double change_high : changes) {
        const double high = round_to_tenth(range.high + change_high);
        if (high > max || high < defaults.high) continue;
        if (change_low == 0.0 && change_high == 0.0) continue;
        if (low + interval > high) continue;
        choices[count++] = {low, high};
      }
    }
    if (count == 0) return range;
    return choices[static_cast<std::size_t>(rng.integer(0, count - 1))];
  }

  static std::string shortest(double x) {
    if (x == 0.0) x = 0.0;  // print -0 as 0
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);
    return std::string(buffer, result.ptr);
  }
  static std::string format_range(const TerrainRange& r) {
    std::ostringstream out;
    out << '[' << r.low << ", " << r.high << ']';
    return out.str();
  }
};

inline void TerrainMutation::validate(const std::string& where) const {
  const auto check = [&](const char* key, double value, double max) {
    if (!(value >= 0.0 && value <= max))
      throw Error::invalid(where, key, value, "a bound in [0, " + std::to_string(max) + "]");
  };
  check("max_ground_roughness", max_ground_roughness, TerrainEncoding::max_ground_roughness);
  check("max_pit_gap", max_pit_gap, TerrainEncoding::max_pit_gap);
  check("max_stump_height", max_stump_height, TerrainEncoding::max_stump_height);
  check("max_stair_height", max_stair_height, TerrainEncoding::max_stair_height);
  if (!roughness && !pit && !stump && !stair) throw Error(where + ": no mutation category enabled");
}

/// Original POET's hand-designed novelty metric: the unnormalized Euclidean distance between
/// [ground_roughness, pit_gap low, pit_gap high, stump_height low, stump_height high]
/// (absent ranges count as 0, as in POET's `env2array`).
inline double distance(const TerrainEncoding& a, const TerrainEncoding& b) {
  const double d[5] = {a.ground_roughness - b.ground_roughness, a.pit_gap.low - b.pit_gap.low,
                       a.pit_gap.high - b.pit_gap.high, a.stump_height.low - b.stump_height.low,
                       a.stump_height.high - b.stump_height.high};
  double sum = 0.0;
  for (double x : d) sum += x * x;
  return std::sqrt(sum);
}

}  // namespace roel::envs

/// A terrain encoding inside another table (a DADS-DR region's bounds): read as the encoding
/// reads itself (its "name" ignored, −0 roughness as 0).
template <>
struct roel::SettingCodec<roel::envs::TerrainEncoding> {
  static nlohmann::json to_json(const envs::TerrainEncoding& e) { return e.to_json_object(); }
  static envs::TerrainEncoding from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_object()) throw Error::invalid(where, key, v.dump(), "a terrain encoding, a JSON object");
    return envs::TerrainEncoding::from_json_object(v, where + " (" + key + ")");
  }
};
