// libFuzzer target: the JSON configuration readers (PoetConfig, SacConfig) and the encoding
// readers (TerrainEncoding, PointMassEncoding). Any text either loads or is refused with
// roel::Error (malformed JSON included); no other exception, crash or silent NaN gets through,
// and what loads serializes and loads back equal.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include <roel/envs/point_mass.hpp>
#include <roel/envs/terrain_encoding.hpp>
#include <roel/poet/config.hpp>
#include <roel/rl/sac.hpp>

namespace {
[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "config: %s\n", what);
  std::abort();
}

template <class Read>
void refused_or_loaded(Read read) {
  try {
    read();
  } catch (const roel::Error&) {
  }
  // Any other exception escapes to libFuzzer, which reports it as a crash.
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  refused_or_loaded([&] {
    const auto e = roel::envs::TerrainEncoding::from_json(text);
    if (!(roel::envs::TerrainEncoding::from_json(e.to_json()) == e)) fail("TerrainEncoding does not round-trip");
  });
  refused_or_loaded([&] {
    const auto e = roel::envs::PointMassEncoding::from_json(text);
    if (!(roel::envs::PointMassEncoding::from_json(e.to_json()) == e)) fail("PointMassEncoding does not round-trip");
  });
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    return 0;  // the config readers take parsed JSON; their callers report parse errors
  }
  refused_or_loaded([&] {
    const auto c = roel::poet::PoetConfig::from_json(j, "fuzz.json");
    if (!(roel::poet::PoetConfig::from_json(c.to_json(), "round trip") == c)) fail("PoetConfig does not round-trip");
    if (!std::isfinite(c.mc_lower) || !std::isfinite(c.mc_upper)) fail("PoetConfig accepted a non-finite bound");
  });
  refused_or_loaded([&] {
    const auto c = roel::rl::SacConfig::from_json(j, "fuzz.json");
    if (roel::rl::SacConfig::from_json(c.to_json(), "round trip").to_json() != c.to_json())
      fail("SacConfig does not round-trip");
  });
  return 0;
}
