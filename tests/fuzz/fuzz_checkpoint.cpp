// libFuzzer target: the checkpoint loader, POET::resume on a run directory made of the input.
//
// Input: four sections, config.json, manifest.json, state.json and agents.safetensors, joined
// by the separator below. The first byte picks the mode: even, the files are written as they
// are (the fuzzer meets the manifest's size and SHA-256 checks, as a damaged disk would); odd,
// the manifest's sizes and digests are first recomputed from the sections, so the fuzzer gets
// past them to the state and agent parsers (as a checkpoint written by a buggy program would).
// Either the run resumes, or it is refused with roel::Error; nothing else.
//
// The agents are small DADS learners on PointMass: SAC networks, Adam moments, replay buffer,
// skill dynamics and rng states all go through their loaders.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include <roel/envs/point_mass.hpp>
#include <roel/roel.hpp>

#include "support/fixtures.hpp"

namespace {

using Learner = roel::dads::DadsLearner<roel::envs::PointMass>;
using Poet = roel::poet::POET<roel::envs::PointMass, Learner, roel::poet::PataEc, roel::exec::SerialExecutor>;

constexpr std::string_view separator = "\n#roel-fuzz-section#\n";

/// The agent the seed corpus was written with (tests/fuzz/make_checkpoint_seed in CMake).
Learner fuzz_agent() {
  roel::Rng init(1);
  return Learner(roel::testing::tiny_dads_config({.hidden = {4},
                                                  .batch_size = 4,
                                                  .collect_steps = 8,
                                                  .gradient_steps = 1,
                                                  .replay_capacity = 8,
                                                  .dynamics_steps = 1}),
                 roel::dads::DiscreteUniformPrior(2), init);
}

std::vector<std::string> split(std::string_view bytes) {
  std::vector<std::string> parts;
  for (;;) {
    const auto at = bytes.find(separator);
    if (at == std::string_view::npos) break;
    parts.emplace_back(bytes.substr(0, at));
    bytes.remove_prefix(at + separator.size());
  }
  parts.emplace_back(bytes);
  return parts;
}

void write(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

const std::filesystem::path& run_dir() {
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("roel_fuzz_checkpoint_" + std::to_string(::getpid()));
  return dir;
}

}  // namespace

/// With ROEL_FUZZ_WRITE_SEED=path, writes one valid input (a 2-iteration run's checkpoint) there.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* seed = std::getenv("ROEL_FUZZ_WRITE_SEED")) {
    const auto dir = run_dir() / "seed_run";
    std::filesystem::remove_all(dir);
    roel::poet::PoetConfig config;
    config.iterations = 2;
    config.capacity = 2;
    config.training_steps_per_iteration = 1;
    config.reproduce_every = 1;
    config.reproduction_threshold = -1e9;
    config.mc_lower = -1e9;
    config.mc_upper = 1e9;
    roel::exec::SerialExecutor serial;
    Poet(config, roel::envs::PointMassEncoding{}, fuzz_agent(), serial).run(dir);
    roel::io::RunDirectory run(dir);
    const auto checkpoint = run.checkpoints() / run.checkpoint_names().back();
    std::string input(1, '\0');
    input += roel::io::read_file(run.config_path());
    for (const char* file : {"manifest.json", "state.json", "agents.safetensors"})
      input.append(separator).append(roel::io::read_file(checkpoint / file));
    write(seed, input);
    std::filesystem::remove_all(dir);
    std::printf("wrote %s (%zu bytes)\n", seed, input.size());
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool repair = (data[0] & 1) != 0;
  auto parts = split(std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1));
  if (parts.size() != 4) return 0;
  const auto dir = run_dir() / "run";
  const auto checkpoint = dir / "checkpoints" / "iteration_000001";
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::filesystem::create_directories(checkpoint);
  write(dir / "config.json", parts[0]);
  write(dir / "checkpoints" / "latest", "iteration_000001\n");
  if (repair) {
    try {
      auto manifest = nlohmann::json::parse(parts[1]);
      if (manifest.is_object()) {
        manifest["files"]["state.json"] = {{"bytes", parts[2].size()}, {"sha256", roel::io::sha256_hex(parts[2])}};
        manifest["files"]["agents.safetensors"] = {{"bytes", parts[3].size()},
                                                   {"sha256", roel::io::sha256_hex(parts[3])}};
        parts[1] = manifest.dump();
      }
    } catch (const nlohmann::json::exception&) {
    }
  }
  write(checkpoint / "manifest.json", parts[1]);
  write(checkpoint / "state.json", parts[2]);
  write(checkpoint / "agents.safetensors", parts[3]);
  try {
    roel::exec::SerialExecutor serial;
    auto poet = Poet::resume(dir, fuzz_agent(), serial);
    if (std::getenv("ROEL_FUZZ_VERBOSE")) std::printf("resumed at iteration %d\n", poet.iteration());
  } catch (const roel::Error& e) {
    if (std::getenv("ROEL_FUZZ_VERBOSE")) std::printf("refused: %s\n", e.what());
  }
  return 0;
}
