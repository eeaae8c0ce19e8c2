#pragma once
/// Deterministic random streams.
///
/// Every random draw in roel comes from an `Rng` derived from (master seed, ids...), e.g.
/// (seed, pair id, iteration, purpose), so a run is the same on 1 thread, N threads or N
/// processes: no stream is shared between jobs. The generator is xoshiro256++ seeded through
/// SplitMix64; uniform and normal variates are computed here rather than by <random>'s
/// distributions, whose output differs between standard libraries.
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string>
#include <string_view>

#include "roel/core/error.hpp"

#include <nlohmann/json.hpp>

namespace roel {

/// SplitMix64 finalizer: a bijective 64-bit mix, used to derive stream seeds.
constexpr std::uint64_t mix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Purposes for named streams; any integer works, these keep call sites readable.
enum class Purpose : std::uint64_t {
  initialization = 1,
  exploration = 2,
  replay_sampling = 3,
  environment = 4,
  skill_prior = 5,
  mutation = 6,
  evaluation = 7,
  terrain = 8,
  training = 9,
  transfer = 10,
  minimal_criterion = 11,
  novelty = 12,
  initial_agent = 13,
};

class Rng {
 public:
  using result_type = std::uint64_t;

  explicit Rng(std::uint64_t seed = 0) noexcept { seed_with(seed); }

  /// A stream for (seed, ids...): independent of every other tuple of ids.
  static Rng stream(std::uint64_t seed, std::initializer_list<std::uint64_t> ids) noexcept {
    std::uint64_t h = mix64(seed);
    for (std::uint64_t id : ids) h = mix64(h ^ mix64(id + 0x632BE59BD9B4E019ull));
    return Rng(h);
  }
  static Rng stream(std::uint64_t seed, std::initializer_list<std::uint64_t> ids, Purpose purpose) noexcept {
    Rng base = stream(seed, ids);
    return Rng(mix64(base.next() ^ static_cast<std::uint64_t>(purpose)));
  }

  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return std::numeric_limits<result_type>::max(); }
  result_type operator()() noexcept { return next(); }

  result_type next() noexcept {
    const std::uint64_t result = rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [lo, hi] (inclusive, as Python's randint), unbiased by rejection.
  std::int64_t integer(std::int64_t lo, std::int64_t hi) {
    if (hi < lo) throw Error("Rng::integer: empty range");
    const std::uint64_t span = static_cast<std::uint64_t>(hi - lo) + 1;
    if (span == 0) return static_cast<std::int64_t>(next());
    const std::uint64_t limit = max() - max() % span;
    std::uint64_t x;
    do x = next();
    while (x >= limit);
    return lo + static_cast<std::int64_t>(x % span);
  }
  /// Standard normal (Box–Muller; the second variate is cached).
  double normal() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1;
    do u1 = uniform();
    while (u1 <= 0.0);
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    constexpr double two_pi = 6.283185307179586476925286766559;
    spare_ = r * std::sin(two_pi * u2);
    has_spare_ = true;
    return r * std::cos(two_pi * u2);
  }

  /// The full state, for checkpoints: four words plus the cached normal.
  struct State {
    std::array<std::uint64_t, 4> words{};
    bool has_spare = false;
    double spare = 0.0;
  };
  State state() const noexcept { return {s_, has_spare_, spare_}; }
  void set_state(const State& state) noexcept {
    s_ = state.words;
    has_spare_ = state.has_spare;
    spare_ = state.spare;
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  void seed_with(std::uint64_t seed) noexcept {
    std::uint64_t x = seed;
    for (auto& word : s_) {
      x += 0x9E3779B97F4A7C15ull;
      word = mix64(x);
    }
  }

  std::array<std::uint64_t, 4> s_{};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// An Rng's state as JSON ({"words": [4 integers], "has_spare", "spare"}), the form checkpoints
/// store; `spare` round-trips exactly (nlohmann writes the shortest exact decimal).
inline nlohmann::json to_json(const Rng::State& s) {
  return {{"words", s.words}, {"has_spare", s.has_spare}, {"spare", s.spare}};
}
/// Reads `to_json`'s form; throws nlohmann::json::exception on a malformed one (callers name the file).
/// The state `rng_state_to_json` wrote. A missing key or a wrong type is nlohmann's exception
/// (each caller words it for its file); what the types allow but a state cannot be is a
/// roel::Error: a word that is not an unsigned integer (nlohmann would convert 1e30 with
/// undefined behaviour), all words zero (the one state xoshiro never leaves), a spare that is not finite.
inline Rng::State rng_state_from_json(const nlohmann::json& j, std::string_view where = "Rng state") {
  Rng::State s;
  const auto& words = j.at("words");
  bool valid = words.is_array() && words.size() == 4;
  for (std::size_t i = 0; valid && i < 4; ++i) valid = words[i].is_number_unsigned();
  if (valid) s.words = words.get<std::array<std::uint64_t, 4>>();
  if (!valid || s.words == std::array<std::uint64_t, 4>{}) {
    std::string shown = words.dump(-1, ' ', true);  // ASCII, so it can be cut anywhere
    if (shown.size() > 80) shown = shown.substr(0, 77) + "...";
    throw Error::invalid(where, "words", shown, "four unsigned 64-bit integers, not all zero");
  }
  s.has_spare = j.at("has_spare").get<bool>();
  s.spare = j.at("spare").get<double>();
  if (!std::isfinite(s.spare)) throw Error::invalid(where, "spare", s.spare, "a finite number");
  return s;
}

}  // namespace roel
