// Parameter files: the safetensors format byte for byte, MLP save → load, and clear errors for
// truncated, corrupted or mismatched files.
#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include <roel/io/safetensors.hpp>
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
  CHECK_THROWS_AS(roel::io::write_file_atomically(dir / "missing" / "x", "new"), roel::Error);
  CHECK(roel::io::read_file(path) == "old");
  roel::io::write_file_atomically(path, "new");
  CHECK(roel::io::read_file(path) == "new");
  std::size_t leftovers = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename().string().find(".tmp.") != std::string::npos) ++leftovers;
  CHECK(leftovers == 0);
}
