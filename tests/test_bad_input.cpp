// Bad input at the library level: JSON configurations (POET, SAC), environment encodings
// (BipedalWalker terrain, PointMass, a DADS-DR region) and tensor files. Every bad input in the table is refused
// with one roel::Error whose single-line message names the source, the key and what was
// expected; none crashes, none is silently replaced by a default. (Checkpoints: see
// test_checkpoints.cpp; the `roel` command's own keys and exit code 2: the command's tests.)
#include <doctest/doctest.h>

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <roel/core/rng.hpp>
#include <roel/core/settings.hpp>
#include <roel/core/suggest.hpp>
#include <roel/envs/domain_randomization.hpp>
#include <roel/envs/point_mass.hpp>
#include <roel/envs/terrain_encoding.hpp>
#include <roel/io/safetensors.hpp>
#include <roel/poet/config.hpp>
#include <roel/rl/sac.hpp>

namespace {

struct BadInput {
  std::string input;                  ///< shown when the case fails
  std::function<void()> read;         ///< must throw roel::Error
  std::vector<std::string> mentions;  ///< each must appear in the message
};

void poet(std::vector<BadInput>& cases, const std::string& json, std::vector<std::string> mentions) {
  mentions.insert(mentions.begin(), "run.json");
  cases.push_back({"PoetConfig " + json,
                   [json] { roel::poet::PoetConfig::from_json(nlohmann::json::parse(json), "run.json"); }, mentions});
}
void sac(std::vector<BadInput>& cases, const std::string& json, std::vector<std::string> mentions) {
  mentions.insert(mentions.begin(), "agent.json");
  cases.push_back({"SacConfig " + json,
                   [json] { roel::rl::SacConfig::from_json(nlohmann::json::parse(json), "agent.json"); }, mentions});
}
void terrain(std::vector<BadInput>& cases, const std::string& json, std::vector<std::string> mentions) {
  mentions.insert(mentions.begin(), "TerrainEncoding");
  cases.push_back({"TerrainEncoding " + json, [json] { roel::envs::TerrainEncoding::from_json(json); }, mentions});
}
void point_mass(std::vector<BadInput>& cases, const std::string& json, std::vector<std::string> mentions) {
  mentions.insert(mentions.begin(), "PointMassEncoding");
  cases.push_back({"PointMassEncoding " + json, [json] { roel::envs::PointMassEncoding::from_json(json); }, mentions});
}
void region(std::vector<BadInput>& cases, const std::string& json, std::vector<std::string> mentions) {
  mentions.insert(mentions.begin(), "config.json");
  cases.push_back({"EncodingRegion " + json,
                   [json] { roel::envs::EncodingRegion::from_json(nlohmann::json::parse(json), "config.json"); },
                   mentions});
}
void tensors(std::vector<BadInput>& cases, const std::string& name, const std::string& bytes,
             std::vector<std::string> mentions) {
  mentions.insert(mentions.begin(), "weights.safetensors");
  cases.push_back(
      {"safetensors " + name, [bytes] { roel::io::parse_safetensors(bytes, "weights.safetensors"); }, mentions});
}

std::string safetensors_with_header(const std::string& header, const std::string& data = "") {
  std::string out;
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((header.size() >> (8 * i)) & 0xFF));
  return out + header + data;
}

std::vector<BadInput> bad_inputs() {
  std::vector<BadInput> c;
  // POET settings: unknown keys (with a suggestion), wrong types, out of range.
  poet(c, R"({"capcity": 3})", {"'capcity'", "did you mean 'capacity'?"});
  poet(c, R"({"reproduce_evry": 3})", {"did you mean 'reproduce_every'?"});
  poet(c, R"({"xyzzy": 1})", {"'xyzzy'", "a known POET setting"});
  poet(c, R"({"capacity": "6"})", {"'capacity'", "an integer"});
  poet(c, R"({"capacity": 6.5})", {"'capacity'", "an integer"});
  poet(c, R"({"capacity": true})", {"'capacity'", "an integer"});
  poet(c, R"({"capacity": 0})", {"'capacity'", "positive"});
  poet(c, R"({"capacity": -3})", {"'capacity'", "positive"});
  poet(c, R"({"iterations": 4294967297})", {"'iterations'", "at most 2147483647"});
  poet(c, R"({"iterations": -9223372036854775807})", {"'iterations'", "at most"});
  poet(c, R"({"seed": -1})", {"'seed'", "non-negative"});
  poet(c, R"({"seed": 1.5})", {"'seed'", "an integer"});
  poet(c, R"({"mc_lower": "low"})", {"'mc_lower'", "a number"});
  poet(c, R"({"mc_lower": 5, "mc_upper": 1})", {"'mc_upper'", "mc_lower"});
  poet(c, R"({"mc_upper": null})", {"'mc_upper'", "a number"});
  poet(c, R"({"novelty_k": [5]})", {"'novelty_k'", "an integer"});
  poet(c, R"({"transfer_window": 0})", {"'transfer_window'", "positive"});
  poet(c, R"({"log_pata_ec_scores": 1})", {"'log_pata_ec_scores'", "true or false"});
  poet(c, R"([1, 2])", {"a JSON object"});
  // SAC settings.
  sac(c, R"({"discont": 0.9})", {"'discont'", "did you mean 'discount'?"});
  sac(c, R"({"discount": 1.5})", {"'discount'", "[0, 1]"});
  sac(c, R"({"discount": "high"})", {"'discount'", "a number"});
  sac(c, R"({"batch_size": 0})", {"'batch_size'", "positive"});
  sac(c, R"({"batch_size": 4294967552})", {"'batch_size'", "at most 2147483647"});
  sac(c, R"({"actor_hidden": [512, -1]})", {"'actor_hidden'", "positive"});
  sac(c, R"({"actor_hidden": [512, 4294967808]})", {"'actor_hidden'", "at most 2147483647"});
  sac(c, R"({"critic_hidden": 512})", {"'critic_hidden'", "a list, e.g. [512, 512]"});
  sac(c, R"({"init": "xavier"})", {"xavier", "glorot_uniform"});
  sac(c, R"({"alpha": 0})", {"'alpha'", "positive"});
  sac(c, R"({"learn_alpha": "yes"})", {"'learn_alpha'", "true or false"});
  sac(c, R"({"actor_learning_rate": -3e-4})", {"'actor_learning_rate'", "positive"});
  sac(c, R"({"precision": "fp16"})", {"'precision'", "fp32 or bf16"});
  sac(c, R"({"target_entropy": "low"})", {"'target_entropy'", "a number"});
  // Encodings: out of range, malformed, unknown keys, overflowing numbers.
  terrain(c, R"({"ground_roughness": -1})", {"'ground_roughness'", "[0, 10]"});
  terrain(c, R"({"ground_roughness": 1e999})", {"invalid JSON"});  // the fuzzer's find
  terrain(c, R"({"pit_gap": [2, 1]})", {"'pit_gap'"});
  terrain(c, R"({"pit_gap": [1]})", {"'pit_gap'", "[low, high] or []"});
  terrain(c, R"({"stump_height": ["a", 1]})", {"'stump_height'", "a number"});
  terrain(c, R"({"stair_steps": [0.5, 100]})", {"'stair_steps'"});
  terrain(c, R"({"stairs": [1, 2]})", {"'stairs'", "a known TerrainEncoding setting"});
  terrain(c, R"({"pit_gap": [0, 1],)", {"invalid JSON"});
  terrain(c, R"("flat")", {"a JSON object"});
  point_mass(c, R"({"box_size": 100, "friction": 0, "goal": {"x": 0, "y": 0, "radius": 0.1}, "walls": []})",
             {"box_size"});
  point_mass(c, R"({"box_size": 3, "friction": 2, "goal": {"x": 0, "y": 0, "radius": 0.1}, "walls": []})",
             {"friction"});
  point_mass(c, R"({"box_size": 3, "friction": 0, "goal": {"x": 0, "y": 0, "radius": 9}, "walls": []})",
             {"goal.radius"});
  point_mass(c, R"({"box_size": 1e400})", {"not valid JSON"});
  point_mass(c, R"({"box_size": 3, "friction": 0, "goal": {"x": 0, "y": 0, "radius": 0.1}, "walls": [], "color": 1})",
             {"color"});
  point_mass(c, R"({"box_size": 3, "friction": 0, "walls": []})", {"goal"});
  point_mass(c, "{\"box_size\": \xff}", {"not valid JSON"});
  point_mass(c, R"({"box_size": 3, "friction": 0, "goal": {"x": 0, "radius": 0.1}, "walls": []})",
             {"'goal.y'", "(missing)"});
  point_mass(c,
             R"({"box_size": 3, "friction": 0, "goal": {"x": 0, "y": 0, "radius": 0.1},
                 "walls": [{"orientation": "vertical", "position": 0, "from": 0, "to": 1}, {"position": 0, "from": 0, "to": 1}]})",
             {"'walls[1].orientation'", "(missing)"});
  point_mass(c,
             R"({"box_size": 3, "friction": 0, "goal": {"x": 0, "y": 0, "radius": 0.1},
                 "walls": [{"orientation": "diagonal", "position": 0, "from": 0, "to": 1}]})",
             {"'walls[0].orientation'", "horizontal or vertical"});
  // A DADS-DR region (a run's config.json "region"): every key, shares in [0, 1].
  const std::string low = R"({"ground_roughness": 0})", high = R"({"ground_roughness": 1, "pit_gap": [0, 2]})";
  auto region_json = [&](const std::string& extra) {
    return R"({"low": )" + low + R"(, "high": )" + high + R"(, "pit_fraction": 0.5, "stump_fraction": 0)" + extra + "}";
  };
  region(c, region_json(R"(, "stair_fraction": 0, "stairs_fraction": 0)"),
         {"'stairs_fraction'", "a known encoding region setting", "stair_fraction"});
  region(c, region_json(""), {"'stair_fraction'", "(missing)"});
  region(c, region_json(R"(, "stair_fraction": 1.5)"), {"'stair_fraction'", "1.5", "[0, 1]"});
  region(c, region_json(R"(, "stair_fraction": "none")"), {"'stair_fraction'", "a number"});
  region(c, R"({"low": 1, "high": {}, "pit_fraction": 0, "stump_fraction": 0, "stair_fraction": 0})",
         {"'low'", "a terrain encoding"});
  // A bad encoding inside the region names the file and which encoding (it said "TerrainEncoding").
  region(c,
         R"({"low": {"stump_width": [3, 1]}, "high": {}, "pit_fraction": 0, "stump_fraction": 0, "stair_fraction": 0})",
         {"config.json (low): key 'stump_width' = [3, 1]"});
  // Tensor files (more in test_io.cpp: every truncation, corrupted headers, wrong shapes).
  tensors(c, "empty", "", {"truncated"});
  tensors(c, "huge header length", std::string("\xff\xff\xff\xff\xff\xff\xff\x7f", 8) + "{}",
          {"exceeds the file size"});
  tensors(c, "header not JSON", safetensors_with_header("{\"a\": "), {"not JSON"});
  tensors(c, "header number overflow", safetensors_with_header(R"({"a": 1e999})"), {"not JSON"});
  tensors(c, "F16 tensor", safetensors_with_header(R"({"a":{"dtype":"F16","shape":[1],"data_offsets":[0,2]}})", "xx"),
          {"'a'", "F16", "F32"});
  tensors(c, "offsets past the end",
          safetensors_with_header(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})", "abcd"),
          {"'a'", "outside"});
  tensors(c, "shape and bytes disagree",
          safetensors_with_header(R"({"a":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", "abcdefgh"),
          {"'a'", "needs 12"});
  tensors(c, "negative dimension",
          safetensors_with_header(R"({"a":{"dtype":"F32","shape":[-1],"data_offsets":[0,0]}})"),
          {"'a'", "non-integer dimension"});
  tensors(
      c, "overlapping tensors",
      safetensors_with_header(
          R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"b":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})",
          "abcd"),
      {"overlaps"});
  // Found by the safetensors fuzzer: it loaded, and saving it back threw.
  tensors(c, "empty tensor name",
          safetensors_with_header(R"({"":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", "abcd"),
          {"tensor name", "non-empty name"});
  tensors(c, "metadata not strings", safetensors_with_header(R"({"__metadata__":{"k":1}})"), {"__metadata__", "'k'"});
  // Found by reading the readers against their writers: each loaded, and could not be saved back
  // (a dimension that became -1), kept one of two tensors silently, or overflowed the stack.
  tensors(c, "dimension above int64 after a zero one",
          safetensors_with_header(R"({"a":{"dtype":"F32","shape":[0,18446744073709551615],"data_offsets":[0,0]}})"),
          {"'a'", "shape overflows"});
  tensors(
      c, "one name twice",
      safetensors_with_header(
          R"({"a":{"dtype":"F32","shape":[0],"data_offsets":[0,0]},"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})",
          "abcd"),
      {"'a'", "each key once"});
  tensors(c, "a dtype nested a million levels",
          safetensors_with_header("{\"a\":{\"dtype\":" + std::string(1000000, '[') + std::string(1000000, ']') +
                                  ",\"shape\":[0],\"data_offsets\":[0,0]}}"),
          {"'nesting'", "at most 64 levels"});
  terrain(c, "{\"pit_gap\": " + std::string(1000000, '[') + std::string(1000000, ']') + "}", {"'nesting'"});
  terrain(c, R"({"pit_gap": [1, 2], "pit_gap": [3, 4]})", {"'pit_gap'", "each key once"});
  // Values the JSON types allow but the C++ ones cannot hold (the conversion was undefined
  // behaviour) or a state cannot be.
  c.push_back({"a float setting of 1e300",
               [] { roel::SettingCodec<float>::from_json(nlohmann::json(1e300), "settings.json", "scale"); },
               {"settings.json", "'scale'", "magnitude at most 3.4e+38"}});
  for (const char* words : {"[1e30, 1, 2, 3]", "[0, 0, 0, 0]", "[1, 2, 3]", "[-1, 2, 3, 4]"}) {
    const std::string state = std::string(R"({"words": )") + words + R"(, "has_spare": false, "spare": 0})";
    c.push_back({std::string("an rng state with words ") + words,
                 [state] { roel::rng_state_from_json(nlohmann::json::parse(state), "agents.safetensors"); },
                 {"agents.safetensors", "'words'", "four unsigned 64-bit integers, not all zero"}});
  }
  return c;
}

}  // namespace

TEST_CASE("every bad input in the table is refused with one clear roel::Error line") {
  const auto cases = bad_inputs();
  int refused = 0;
  for (const auto& bad : cases) {
    CAPTURE(bad.input);
    std::string message;
    bool threw_error = false;
    try {
      bad.read();
    } catch (const roel::Error& e) {
      threw_error = true;
      message = e.what();
    }
    CHECK(threw_error);
    CAPTURE(message);
    CHECK(message.find('\n') == std::string::npos);
    for (const auto& m : bad.mentions) CHECK_MESSAGE(message.find(m) != std::string::npos, "expected mention: ", m);
    refused += threw_error ? 1 : 0;
  }
  MESSAGE(refused, " of ", cases.size(), " bad inputs refused with roel::Error");
  CHECK(refused == static_cast<int>(cases.size()));
}

TEST_CASE("good inputs next to the bad ones load") {
  CHECK(roel::poet::PoetConfig::from_json(nlohmann::json::parse(R"({"capacity": 3, "seed": 18446744073709551615})"))
            .capacity == 3);
  CHECK(roel::poet::PoetConfig::from_json(nlohmann::json::parse(R"({"iterations": 2147483647})")).iterations ==
        2147483647);
  CHECK(
      roel::rl::SacConfig::from_json(nlohmann::json::parse(R"({"actor_hidden": [8, 8]})"), "agent.json").actor_hidden ==
      std::vector<int>{8, 8});
  CHECK(roel::envs::TerrainEncoding::from_json(R"({"pit_gap": [0.5, 1]})").pit_gap.low == 0.5);
}

TEST_CASE("the suggestion is the nearest known key, and only when it is near") {
  const std::vector<std::string> known{"capacity", "iterations", "seed"};
  CHECK(roel::did_you_mean("capcity", known) == " (did you mean 'capacity'?)");
  CHECK(roel::did_you_mean("iteration", known) == " (did you mean 'iterations'?)");
  CHECK(roel::did_you_mean("sead", known) == " (did you mean 'seed'?)");
  CHECK(roel::did_you_mean("learning_rate", known).empty());
  CHECK(roel::edit_distance("kitten", "sitting") == 3);
}
