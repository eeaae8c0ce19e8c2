#pragma once
/// Domain randomization over POET terrains — the paper's DADS-DR baseline (§4, §5.2): DADS
/// trained on a walker whose terrain encoding is drawn anew for every episode from the region
/// of encodings a ROEL run visited.
///
/// `EncodingRegion` is that region: per field, the envelope of what the visited encodings held
/// (roughness [min, max]; for a range field, [smallest low, largest high]), and per obstacle
/// type the fraction of visited encodings that had it. A draw keeps each obstacle type with
/// that probability and samples each of its ranges inside the envelope, so every field of a
/// draw lies within what ROEL trained on, but combinations are random rather than directed.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/envs/bipedal_walker.hpp"
#include "roel/envs/terrain_encoding.hpp"

namespace roel::envs {

struct EncodingRegion {
  TerrainEncoding low;          ///< per field the smallest value seen (a range's low: the smallest low)
  TerrainEncoding high;         ///< per field the largest value seen (a range's high: the largest high)
  double pit_fraction = 0.0;    ///< share of visited encodings with pits
  double stump_fraction = 0.0;  ///< ... with stumps
  double stair_fraction = 0.0;  ///< ... with stairs

  /// The region spanned by `visited` (at least one encoding).
  static EncodingRegion spanned_by(std::span<const TerrainEncoding> visited) {
    if (visited.empty()) throw Error("EncodingRegion: no encodings to span");
    EncodingRegion r;
    r.low.ground_roughness = r.high.ground_roughness = visited.front().ground_roughness;
    // One obstacle type's ranges: the first encoding that has the type sets them, later ones widen.
    using Field = TerrainRange TerrainEncoding::*;
    auto widen = [&](const TerrainEncoding& e, std::initializer_list<Field> fields, double& count) {
      for (Field f : fields) {
        TerrainRange &lo = r.low.*f, &hi = r.high.*f;
        const TerrainRange& v = e.*f;
        if (count == 0.0) {
          lo = hi = v;
          continue;
        }
        lo.low = std::min(lo.low, v.low);
        lo.high = std::min(lo.high, v.high);
        hi.low = std::max(hi.low, v.low);
        hi.high = std::max(hi.high, v.high);
      }
      count += 1.0;
    };
    for (const auto& e : visited) {
      r.low.ground_roughness = std::min(r.low.ground_roughness, e.ground_roughness);
      r.high.ground_roughness = std::max(r.high.ground_roughness, e.ground_roughness);
      if (e.has_pits()) widen(e, {&TerrainEncoding::pit_gap}, r.pit_fraction);
      if (e.has_stumps())
        widen(e, {&TerrainEncoding::stump_width, &TerrainEncoding::stump_height, &TerrainEncoding::stump_float},
              r.stump_fraction);
      if (e.has_stairs())
        widen(e, {&TerrainEncoding::stair_height, &TerrainEncoding::stair_width, &TerrainEncoding::stair_steps},
              r.stair_fraction);
    }
    const double n = static_cast<double>(visited.size());
    r.pit_fraction /= n;
    r.stump_fraction /= n;
    r.stair_fraction /= n;
    return r;
  }

  /// One encoding of the region, drawn from `rng`.
  TerrainEncoding sample(Rng& rng) const {
    TerrainEncoding e;
    e.ground_roughness = std::nearbyint(rng.uniform(low.ground_roughness, high.ground_roughness) * 10.0) / 10.0;
    e.ground_roughness = std::clamp(e.ground_roughness, low.ground_roughness, high.ground_roughness);
    // A range inside the envelope [low.low, high.high]: two draws, sorted (integers rounded).
    auto draw = [&](const TerrainRange& lo, const TerrainRange& hi, bool integer) {
      double a = rng.uniform(lo.low, hi.high), b = rng.uniform(lo.low, hi.high);
      if (integer) {
        a = std::clamp(std::nearbyint(a), lo.low, hi.high);
        b = std::clamp(std::nearbyint(b), lo.low, hi.high);
      }
      return TerrainRange{std::min(a, b), std::max(a, b)};
    };
    if (rng.uniform(0.0, 1.0) < pit_fraction) {
      e.pit_gap = draw(low.pit_gap, high.pit_gap, false);
      if (!e.pit_gap.configured()) e.pit_gap = high.pit_gap;
    }
    if (rng.uniform(0.0, 1.0) < stump_fraction) {
      e.stump_width = draw(low.stump_width, high.stump_width, true);
      e.stump_height = draw(low.stump_height, high.stump_height, false);
      e.stump_float = draw(low.stump_float, high.stump_float, true);
      if (!e.stump_height.configured()) e.stump_height = high.stump_height;
      if (!e.stump_float.configured()) e.stump_float = high.stump_float;
    }
    if (rng.uniform(0.0, 1.0) < stair_fraction) {
      e.stair_height = draw(low.stair_height, high.stair_height, false);
      e.stair_width = draw(low.stair_width, high.stair_width, true);
      e.stair_steps = draw(low.stair_steps, high.stair_steps, true);
      if (!e.stair_height.configured()) e.stair_height = high.stair_height;
    }
    e.validate();
    return e;
  }

  /// The region as a settings table (core/settings.hpp): its JSON (a DADS-DR run's
  /// config.json "region"), every key required.
  static constexpr const char* settings_name = "encoding region";
  static constexpr bool settings_complete = true;
  template <class F>
  static void for_each_setting(F&& f) {
    f("low", &EncodingRegion::low, "per field the smallest value visited");
    f("high", &EncodingRegion::high, "per field the largest value visited");
    f("pit_fraction", &EncodingRegion::pit_fraction, "share of visited encodings with pits");
    f("stump_fraction", &EncodingRegion::stump_fraction, "share of visited encodings with stumps");
    f("stair_fraction", &EncodingRegion::stair_fraction, "share of visited encodings with stairs");
  }
  /// Throws roel::Error naming a share outside [0, 1], a field whose low exceeds its high (per
  /// bound of a range), or an obstacle type drawn (fraction > 0) that low lacks: so that
  /// `sample` can only draw valid encodings. (`low` and `high` are valid encodings each.)
  void validate(const std::string& where) const {
    for (const auto& [key, value] :
         {std::pair{"pit_fraction", pit_fraction}, std::pair{"stump_fraction", stump_fraction},
          std::pair{"stair_fraction", stair_fraction}})
      if (!(value >= 0.0 && value <= 1.0)) throw Error::invalid(where, key, value, "a share in [0, 1]");
    // sample() clamps to [low, high] (std::clamp needs low <= high) and draws a range's bounds
    // from [low.low, high.high].
    if (!(low.ground_roughness <= high.ground_roughness))
      throw Error::invalid(where, "low.ground_roughness", low.ground_roughness,
                           "at most high.ground_roughness = " + format_number(high.ground_roughness));
    TerrainEncoding::for_each_setting([&](const char* key, auto member, const char*) {
      if constexpr (std::is_same_v<decltype(member), TerrainRange TerrainEncoding::*>) {
        const TerrainRange &lo = low.*member, &hi = high.*member;
        if (!(lo.low <= hi.low && lo.high <= hi.high))
          throw Error::invalid(where, std::string("low.") + key, format_range(lo),
                               "bounds at most high." + std::string(key) + " = " + format_range(hi));
      }
    });
    // A type drawn from a low without it could draw [0, 0] for one of its ranges (a partial
    // type); with it in low (and low <= high) every draw of the type is configured.
    const auto drawn = [&](const char* fraction_key, double fraction, bool in_low, const char* first_key,
                           const TerrainRange& first, const char* type) {
      if (fraction > 0.0 && !in_low)
        throw Error::invalid(where, std::string("low.") + first_key, format_range(first),
                             std::string(type) + " configured in low, as " + fraction_key + " = " +
                                 format_number(fraction) + " draws them");
    };
    drawn("pit_fraction", pit_fraction, low.has_pits(), "pit_gap", low.pit_gap, "pits");
    drawn("stump_fraction", stump_fraction, low.has_stumps(), "stump_width", low.stump_width, "stumps");
    drawn("stair_fraction", stair_fraction, low.has_stairs(), "stair_height", low.stair_height, "stairs");
  }
  nlohmann::json to_json() const { return settings_to_json(*this); }
  static EncodingRegion from_json(const nlohmann::json& j, const std::string& where) {
    return settings_from_json<EncodingRegion>(j, where);
  }

 private:
  static std::string format_number(double x) {
    std::ostringstream out;
    out << x;
    return out.str();
  }
  static std::string format_range(const TerrainRange& r) {
    return "[" + format_number(r.low) + ", " + format_number(r.high) + "]";
  }
};

/// BipedalWalker whose terrain is redrawn from an `EncodingRegion` at every reset (a new
/// encoding and a new terrain seed, both from the reset's rng stream) — also gym's walker,
/// whose terrain is new each episode: the region of one encoding, with gym's time limit in
/// `options` (1600 steps for BipedalWalker-v3, 2000 for hardcore; POET's 2000 by default).
class DomainRandomizedWalker {
 public:
  static constexpr int observation_dim = BipedalWalker::observation_dim;
  static constexpr int action_dim = BipedalWalker::action_dim;

  explicit DomainRandomizedWalker(EncodingRegion region, BipedalWalkerOptions options = {})
      : region_(std::move(region)), options_(std::move(options)) {
    region_.validate("DomainRandomizedWalker region");  // a region made in code, not read: before a reset draws from it
  }

  void reset(Rng& rng) {
    const TerrainEncoding encoding = region_.sample(rng);
    walker_.emplace(encoding, rng.next(), options_);
    walker_->reset(rng);
  }
  StepResult step(ConstVectorRef action) {
    if (!walker_) throw Error("DomainRandomizedWalker: step before reset");
    return walker_->step(action);
  }
  const BipedalWalker::Observation& observation() const {
    if (!walker_) throw Error("DomainRandomizedWalker: observation before reset");
    return walker_->observation();
  }
  const EncodingRegion& region() const noexcept { return region_; }
  const BipedalWalkerOptions& options() const noexcept { return options_; }
  /// The encoding of the current episode (after a reset).
  const TerrainEncoding& encoding() const {
    if (!walker_) throw Error("DomainRandomizedWalker: encoding before reset");
    return walker_->encoding();
  }

 private:
  EncodingRegion region_;
  BipedalWalkerOptions options_;
  std::optional<BipedalWalker> walker_;
};

}  // namespace roel::envs
