// Parameter files: the safetensors format byte for byte, MLP save → load, and clear errors for
// truncated, corrupted or mismatched files; the readers and writers under every file roel
// keeps (whole-file reads, JSON with its limits, run directories, SHA256SUMS).
#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include <roel/core/json.hpp>
#include <roel/envs/terrain_encoding.hpp>
#include <roel/io/run_directory.hpp>
#include <roel/io/safetensors.hpp>
#include <roel/io/sha256sums.hpp>
#include <roel/nn/mlp_io.hpp>

#include "support/fixtures.hpp"

namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path dir = roel::testing::scratch_dir("test_io", name);
  fs::create_directories(dir);
  return dir;
}

std::string u64_le(std::uint64_t v) {
  std::string s;
  for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  return s;
}

roel::io::TensorFile small_file() {
  roel::io::TensorFile f;
  f.tensors.push_back({"a", {2, 2}, {1.0f, 2.0f, 3.0f, 4.0f}});
  f.tensors.push_back({"b", {1}, {-0.5f}});
  return f;
}

}  // namespace

TEST_CASE("safetensors bytes follow the published format exactly") {
  // Spec: u64 little-endian header length N; N bytes of JSON padded with spaces to a multiple
  // of 8; then the raw little-endian tensor bytes at data_offsets relative to the data start.
  roel::io::TensorFile f;
  f.tensors.push_back({"w", {2}, {1.0f, -2.0f}});
  const std::string json = R"({"w":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})";
  std::string padded = json;
  while (padded.size() % 8) padded.push_back(' ');
  // 1.0f = 0x3F800000, −2.0f = 0xC0000000, little-endian.
  const std::string data("\x00\x00\x80\x3F\x00\x00\x00\xC0", 8);
  CHECK(roel::io::serialize_safetensors(f) == u64_le(padded.size()) + padded + data);
  CHECK(padded.size() == 56);
}

TEST_CASE("safetensors metadata comes first in the header, as the reference writer puts it") {
  roel::io::TensorFile f;
  f.metadata["format"] = "pt";
  f.tensors.push_back({"x", {}, {3.0f}});  // a scalar: shape []
  const std::string bytes = roel::io::serialize_safetensors(f);
  const std::string json = R"({"__metadata__":{"format":"pt"},"x":{"dtype":"F32","shape":[],"data_offsets":[0,4]}})";
  CHECK(bytes.substr(8, json.size()) == json);
  const auto back = roel::io::parse_safetensors(bytes, "mem");
  CHECK(back.metadata.at("format") == "pt");
  CHECK(back.tensors.at(0).data.at(0) == 3.0f);
}

TEST_CASE("safetensors save then load round-trips tensors exactly") {
  const fs::path path = temp_dir("roundtrip") / "t.safetensors";
  roel::io::save_safetensors(path, small_file());
  const auto back = roel::io::load_safetensors(path);
  REQUIRE(back.tensors.size() == 2);
  CHECK(back.tensors[0].name == "a");
  CHECK(back.tensors[0].shape == std::vector<std::int64_t>{2, 2});
  CHECK(back.tensors[0].data == std::vector<float>{1, 2, 3, 4});
  CHECK(back.tensors[1].data == std::vector<float>{-0.5f});
}

TEST_CASE("a truncated safetensors file is refused with a clear error, at every length") {
  const std::string bytes = roel::io::serialize_safetensors(small_file());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    CAPTURE(n);
    CHECK_THROWS_WITH_AS(roel::io::parse_safetensors(bytes.substr(0, n), "cut.safetensors"),
                         doctest::Contains("cut.safetensors: not a valid safetensors file"), roel::Error);
  }
}

TEST_CASE("empty tensors between others round-trip in file order") {
  // An archived agent's released replay buffer is a set of 0-element tensors at the same offset
  // as the next tensor; the kill -9 test found the reader refusing such files.
  roel::io::TensorFile f;
  f.tensors.push_back({"z", {2}, {1.0f, 2.0f}});
  f.tensors.push_back({"y_empty", {0, 3}, {}});
  f.tensors.push_back({"x", {1}, {3.0f}});
  f.tensors.push_back({"w_empty", {0}, {}});
  const auto back = roel::io::parse_safetensors(roel::io::serialize_safetensors(f), "mem");
  REQUIRE(back.tensors.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(back.tensors[i].name == f.tensors[i].name);
    CHECK(back.tensors[i].shape == f.tensors[i].shape);
    CHECK(back.tensors[i].data == f.tensors[i].data);
  }
}

TEST_CASE("corrupted safetensors headers are refused naming the problem") {
  const std::string good = roel::io::serialize_safetensors(small_file());
  auto with_header = [](const std::string& json, std::size_t data_bytes) {
    return u64_le(json.size()) + json + std::string(data_bytes, '\0');
  };
  CHECK_THROWS_WITH_AS(roel::io::parse_safetensors(with_header("{not json", 0), "f"), doctest::Contains("not JSON"),
                       roel::Error);
  CHECK_THROWS_WITH_AS(
      roel::io::parse_safetensors(with_header(R"({"a":{"dtype":"F16","shape":[1],"data_offsets":[0,2]}})", 2), "f"),
      doctest::Contains("dtype"), roel::Error);
  CHECK_THROWS_WITH_AS(
      roel::io::parse_safetensors(with_header(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,4]}})", 4), "f"),
      doctest::Contains("shape needs 8"), roel::Error);
  CHECK_THROWS_WITH_AS(
      roel::io::parse_safetensors(with_header(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", 8), "f"),
      doctest::Contains("gap"), roel::Error);
  CHECK_THROWS_WITH_AS(
      roel::io::parse_safetensors(with_header(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", 12), "f"),
      doctest::Contains("trailing"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::io::parse_safetensors(with_header(R"([1,2])", 0), "f"),
                       doctest::Contains("not a JSON object"), roel::Error);
  // A header length far beyond the file.
  std::string huge = good;
  huge.replace(0, 8, u64_le(1ull << 40));
  CHECK_THROWS_WITH_AS(roel::io::parse_safetensors(huge, "f"), doctest::Contains("exceeds the file size"), roel::Error);
}

TEST_CASE("an MLP saved as safetensors loads back bit for bit, in PyTorch's Linear layout") {
  roel::Rng rng(21);
  roel::nn::Mlp<float> mlp({3, {4}, 2}, roel::nn::Init::glorot_uniform, rng);
  mlp.bias(0).setRandom();
  roel::io::TensorFile f;
  roel::nn::append_tensors(f, mlp, "actor");
  REQUIRE(f.tensors.size() == 4);
  CHECK(f.tensors[0].name == "actor.0.weight");
  CHECK(f.tensors[0].shape == std::vector<std::int64_t>{4, 3});
  // Row-major [out, in]: element (i, j) at i·in + j.
  CHECK(f.tensors[0].data[1 * 3 + 2] == mlp.weight(0)(1, 2));

  const fs::path path = temp_dir("mlp") / "actor.safetensors";
  roel::io::save_safetensors(path, f);
  roel::nn::Mlp<float> back({3, {4}, 2});
  roel::nn::load_tensors(back, roel::io::load_safetensors(path), "actor", path.string());
  CHECK(back.parameters() == mlp.parameters());
}

TEST_CASE("loading weights into a network of another shape is refused and names the tensor") {
  roel::Rng rng(22);
  roel::nn::Mlp<float> mlp({3, {4}, 2}, roel::nn::Init::glorot_uniform, rng);
  roel::io::TensorFile f;
  roel::nn::append_tensors(f, mlp, "critic");
  roel::nn::Mlp<float> wider({3, {5}, 2});
  CHECK_THROWS_WITH_AS(roel::nn::load_tensors(wider, f, "critic", "c.safetensors"),
                       doctest::Contains("critic.0.weight"), roel::Error);
  roel::nn::Mlp<float> deeper({3, {4, 4}, 2});
  CHECK_THROWS_WITH_AS(roel::nn::load_tensors(deeper, f, "critic", "c.safetensors"),
                       doctest::Contains("critic.1.weight"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::nn::load_tensors(mlp, f, "actor", "c.safetensors"), doctest::Contains("missing"),
                       roel::Error);
}

TEST_CASE("an atomic write that fails leaves the previous file intact") {
  const fs::path dir = temp_dir("atomic");
  const fs::path path = dir / "state.json";
  roel::io::write_file_atomically(path, "old");
  // A target inside a missing directory cannot be written: error, and nothing else changes.
  CHECK_THROWS_WITH_AS(roel::io::write_file_atomically(dir / "missing" / "x", "new"), doctest::Contains("missing/x"),
                       roel::Error);
  CHECK(roel::io::read_file(path) == "old");
  roel::io::write_file_atomically(path, "new");
  CHECK(roel::io::read_file(path) == "new");
  std::size_t leftovers = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename().string().find(".tmp.") != std::string::npos) ++leftovers;
  CHECK(leftovers == 0);
}

TEST_CASE("a failed read is a roel::Error naming the file: a directory, an I/O error") {
  const fs::path dir = temp_dir("read");
  CHECK_THROWS_WITH_AS(roel::io::read_file(dir),
                       doctest::Contains((dir.string() + ": cannot read: Is a directory").c_str()), roel::Error);
  // Address 0 of a process is never mapped: reading /proc/self/mem there fails with EIO, as a
  // damaged disk would (the stream it replaced threw std::ios_base::failure without the path).
  CHECK_THROWS_WITH_AS(roel::io::read_file("/proc/self/mem"), doctest::Contains("/proc/self/mem: read failed"),
                       roel::Error);
  // Files whose size stat does not know (0 for /proc files) and files longer than one read.
  CHECK(roel::io::read_file("/proc/self/status").find("Pid:") != std::string::npos);
  std::string big(1 << 20, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 7919 % 251);
  roel::io::write_file_atomically(dir / "big", big);
  CHECK(roel::io::read_file(dir / "big") == big);
  roel::io::write_file_atomically(dir / "empty", "");
  CHECK(roel::io::read_file(dir / "empty").empty());
}

TEST_CASE("JSON from a file nests at most 64 levels and names each key once per object") {
  auto nested = [](int levels) { return std::string(levels, '[') + std::string(levels, ']'); };
  CHECK(roel::parse_json(nested(64), "f.json").is_array());
  CHECK_THROWS_WITH_AS(roel::parse_json(nested(65), "f.json"),
                       doctest::Contains("f.json: key 'nesting' = 65: expected at most 64 levels"), roel::Error);
  // A million levels fit in 2 MB; nlohmann parses them, but a dump or copy would overflow the stack.
  CHECK_THROWS_AS(roel::parse_json(nested(1000000), "f.json"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::parse_json(R"({"a": {"b": 1, "c": 2, "b": 3}})", "f.json"),
                       doctest::Contains("f.json: key 'b' = (given twice): expected each key once in an object"),
                       roel::Error);
  // The same key in different objects, and in objects inside arrays, is fine.
  const auto j = roel::parse_json(R"({"b": {"b": 1}, "l": [{"b": 2}, {"b": 3}]})", "f.json");
  CHECK(j["l"][1]["b"] == 3);
  // A long or odd key is shown escaped and cut short: the message stays one line.
  const std::string key = "line\\nbreak" + std::string(200, 'k');
  try {
    roel::parse_json("{\"" + key + "\": 1, \"" + key + "\": 2}", "f.json");
    FAIL("a repeated key was accepted");
  } catch (const roel::Error& e) {
    const std::string message = e.what();
    CHECK(message.find('\n') == std::string::npos);
    CHECK(message.find("line\\nbreak") != std::string::npos);
    CHECK(message.size() < 200);
  }
  // Malformed JSON is still nlohmann's parse_error, which each reader words for its file.
  CHECK_THROWS_AS(roel::parse_json("{", "f.json"), nlohmann::json::parse_error);
  // Through a reader: a terrain encoding nested a million levels deep, or with a key twice.
  CHECK_THROWS_WITH_AS(roel::envs::TerrainEncoding::from_json("{\"pit_gap\": " + nested(1000000) + "}"),
                       doctest::Contains("TerrainEncoding: key 'nesting'"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::envs::TerrainEncoding::from_json(R"({"pit_gap": [1, 2], "pit_gap": [3, 4]})"),
                       doctest::Contains("key 'pit_gap' = (given twice)"), roel::Error);
}

TEST_CASE("is_utf8 accepts exactly the strings nlohmann's JSON parser accepts") {
  // The oracle: nlohmann validates UTF-8 in every string it parses (RFC 3629).
  auto parses = [](const std::string& bytes) { return nlohmann::json::accept("\"" + bytes + "\""); };
  for (const std::string s :
       {"", "plain", "caf\xc3\xa9", "\xe2\x82\xac", "\xf0\x9f\x98\x80", "\xf4\x8f\xbf\xbf", "caf\xe9", "\xc0\x80",
        "\xc1\xbf", "\xe0\x80\x80", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xf5\x80\x80\x80", "\xe2\x82", "\x80", "\xff"})
    CHECK_MESSAGE(roel::is_utf8(s) == parses(s),
                  "bytes: ", nlohmann::json(std::vector<unsigned char>(s.begin(), s.end())).dump());
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> length(0, 6), byte(0x80, 0xFF), ascii(0x20, 0x7E), pick(0, 3);
  int valid = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    std::string s;
    for (int n = length(rng); n > 0; --n) {
      int b = pick(rng) == 0 ? ascii(rng) : byte(rng);
      if (b == '"' || b == '\\') b = 'x';  // JSON escapes are not the question here
      s.push_back(static_cast<char>(b));
    }
    const bool ours = roel::is_utf8(s);
    if (ours != parses(s)) {
      FAIL_CHECK("disagree on ", nlohmann::json(std::vector<unsigned char>(s.begin(), s.end())).dump());
      break;
    }
    valid += ours ? 1 : 0;
  }
  CHECK(valid > 1000);  // the random strings reach the multi-byte branches, not only ASCII
}

TEST_CASE("the safetensors writer refuses what its reader would refuse, and the reader what cannot be saved back") {
  auto refused = [](roel::io::Tensor t) {
    roel::io::TensorFile f;
    f.tensors.push_back(std::move(t));
    CHECK_THROWS_AS(roel::io::serialize_safetensors(f), roel::Error);
  };
  refused({"w", {-1, -1}, {1.0f}});                 // negative dimensions multiply to 1
  refused({"w", {0, -1}, {}});                      // a zero hides the negative one from the count
  refused({"w", {std::int64_t(1) << 62, 16}, {}});  // a byte size beyond 64 bits
  refused({"w\xff", {1}, {1.0f}});                  // not UTF-8: the header is JSON
  refused({"w", {2}, {1.0f}});                      // fewer values than the shape holds
  roel::io::TensorFile meta;
  meta.metadata["k"] = "v\xc3";
  CHECK_THROWS_WITH_AS(roel::io::serialize_safetensors(meta), doctest::Contains("__metadata__"), roel::Error);
  auto with_header = [](const std::string& json) { return u64_le(json.size()) + json; };
  // A dimension above int64 after a zero one: it loaded as -1, and the file saved back was refused.
  CHECK_THROWS_WITH_AS(
      roel::io::parse_safetensors(
          with_header(R"({"a":{"dtype":"F32","shape":[0,18446744073709551615],"data_offsets":[0,0]}})"), "f"),
      doctest::Contains("shape overflows"), roel::Error);
  // A name twice: nlohmann kept the second silently; the writer refuses it.
  CHECK_THROWS_WITH_AS(
      roel::io::parse_safetensors(
          with_header(
              R"({"a":{"dtype":"F32","shape":[0],"data_offsets":[0,0]},"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})") +
              "abcd",
          "f"),
      doctest::Contains("key 'a' = (given twice)"), roel::Error);
  // What does load saves back to the same bytes.
  const std::string good = roel::io::serialize_safetensors(small_file());
  CHECK(roel::io::serialize_safetensors(roel::io::parse_safetensors(good, "f")) == good);
}

TEST_CASE("a run directory refuses what it cannot write or read back, naming the file and key") {
  const fs::path root = temp_dir("run") / "r";
  roel::io::RunDirectory run(root);
  // Linux paths are bytes: a config holding one that is not UTF-8 cannot be JSON.
  const nlohmann::json bad_config = {{"run", {{"from_run", std::string("runs/caf\xe9")}}}};
  CHECK_THROWS_WITH_AS(run.create(bad_config), doctest::Contains("key 'run.from_run' = (bytes that are not UTF-8)"),
                       roel::Error);
  CHECK_FALSE(fs::exists(root));  // refused before anything was created
  run.create({{"seed", 1}});
  CHECK_THROWS_WITH_AS(run.append_metrics({{"iteration", 0}, {"note", std::string("\xc3")}}),
                       doctest::Contains("key 'note'"), roel::Error);
  CHECK_THROWS_WITH_AS(run.write_checkpoint(0, {{"note", std::string("\xff")}}, small_file()),
                       doctest::Contains("state.json: key 'note'"), roel::Error);
  CHECK(run.checkpoint_names().empty());
  // A manifest whose format is not a string (nlohmann's type_error escaped before).
  run.write_checkpoint(0, {{"iteration", 0}}, small_file());
  const fs::path manifest = root / "checkpoints" / "iteration_000000" / "manifest.json";
  auto m = nlohmann::json::parse(roel::io::read_file(manifest));
  for (const nlohmann::json& format : {nlohmann::json(1), nlohmann::json::array()}) {
    m["format"] = format;
    roel::io::write_file_atomically(manifest, m.dump(1));
    CHECK_THROWS_WITH_AS(run.read_latest_checkpoint(),
                         doctest::Contains((manifest.string() + ": key 'format'").c_str()), roel::Error);
  }
  roel::io::write_file_atomically(manifest, "[]");
  CHECK_THROWS_WITH_AS(run.read_latest_checkpoint(), doctest::Contains("key 'format' = (missing)"), roel::Error);
}

TEST_CASE("metrics lines of a later iteration go on resume, even beyond int; damaged ones stay") {
  const fs::path root = temp_dir("metrics") / "r";
  roel::io::RunDirectory run(root);
  run.create({{"seed", 1}});
  for (int i = 0; i < 3; ++i) run.append_metrics({{"iteration", i}});
  roel::io::write_file_atomically(root / "metrics.jsonl", roel::io::read_file(root / "metrics.jsonl") +
                                                              "{\"iteration\": 4294967296}\n7\n"
                                                              "{\"iteration\": 18446744073709551615}\n");
  run.truncate_metrics_after(1);
  // 4294967296 wrapped to 0 as an int and was kept; the uint64 maximum wrapped to -1.
  CHECK(roel::io::read_file(root / "metrics.jsonl") == "{\"iteration\":0}\n{\"iteration\":1}\n7\n");
}

TEST_CASE("listing the checkpoints of a run whose checkpoints/ is a file is a roel::Error") {
  const fs::path root = temp_dir("listing") / "r";
  fs::create_directories(root);
  roel::io::write_file_atomically(root / "checkpoints", "not a directory");
  CHECK_THROWS_WITH_AS(roel::io::RunDirectory(root).checkpoint_names(),
                       doctest::Contains("checkpoints: cannot list the checkpoints"), roel::Error);
}

TEST_CASE("SHA256SUMS: an empty list, a path the system refuses and a file the list leaves out are errors") {
  const fs::path dir = temp_dir("sums");
  fs::create_directories(dir / "agent");
  roel::io::write_file_atomically(dir / "agent" / "config.json", "{}");
  roel::io::write_file_atomically(dir / "agent" / "weights", "w");
  const std::string config_line = roel::io::sha256_hex("{}") + "  agent/config.json\n";
  const std::string weights_line = roel::io::sha256_hex("w") + "  agent/weights\n";
  const fs::path sums = dir / "SHA256SUMS";
  roel::io::write_file_atomically(sums, config_line + weights_line);
  CHECK(roel::io::verify_sha256sums(sums, "agent", {"config.json", "weights"}) == 2);
  roel::io::write_file_atomically(sums, "");
  CHECK_THROWS_WITH_AS(roel::io::verify_sha256sums(sums, "agent"), doctest::Contains("key 'entries' = 0"), roel::Error);
  // A truncated list: the weights' line is gone, so they would load unchecked.
  roel::io::write_file_atomically(sums, config_line);
  CHECK_THROWS_WITH_AS(roel::io::verify_sha256sums(sums, "agent", {"config.json", "weights"}),
                       doctest::Contains("(none for agent/weights)"), roel::Error);
  CHECK(roel::io::verify_sha256sums(sums, "agent", {"config.json", "absent"}) == 1);  // only files that are there
  // A name longer than the file system allows (std::filesystem threw filesystem_error).
  roel::io::write_file_atomically(sums, config_line + std::string(64, 'a') + "  agent/" + std::string(300, 'n') + "\n");
  CHECK_THROWS_WITH_AS(roel::io::verify_sha256sums(sums, "agent"), doctest::Contains("but missing"), roel::Error);
}
