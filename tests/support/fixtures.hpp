#pragma once
// What the test programs share (the doctest suites, the kill test's crash_run, the MPI test and
// the checkpoint fuzzer): a scratch directory per process, the real DADS learner made tiny so a
// whole POET run takes seconds, small POET settings, and a run's metrics without wall-clock times.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <roel/dads/learner.hpp>
#include <roel/io/run_directory.hpp>
#include <roel/poet/config.hpp>

namespace roel::testing {

/// <tmp>/roel_<suite>_<pid>_<name>, emptied: processes running side by side never share one.
inline std::filesystem::path scratch_dir(const std::string& suite, const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("roel_" + suite + "_" + std::to_string(::getpid()) + (name.empty() ? "" : "_" + name));
  std::filesystem::remove_all(dir);
  return dir;
}

/// The sizes of a tiny DADS learner (every network `hidden`, one evaluation episode).
struct TinyDads {
  std::vector<int> hidden{16, 16};
  int batch_size = 32;
  int collect_steps = 60;
  int gradient_steps = 4;
  int replay_capacity = 400;
  int dynamics_steps = 2;
};

inline dads::DadsLearnerConfig tiny_dads_config(const TinyDads& t = {}) {
  dads::DadsLearnerConfig c;
  c.agent.sac.actor_hidden = t.hidden;
  c.agent.sac.critic_hidden = t.hidden;
  c.agent.sac.batch_size = t.batch_size;
  c.agent.collect_steps = t.collect_steps;
  c.agent.gradient_steps = t.gradient_steps;
  c.agent.replay_capacity = t.replay_capacity;
  c.agent.evaluation_episodes = 1;
  c.dynamics.hidden = t.hidden;
  c.dynamics.batch_size = t.batch_size;
  c.dynamics.steps_per_iteration = t.dynamics_steps;
  return c;
}

/// Small POET settings; by default every parent reproduces and every child passes the minimal
/// criterion, so reproduction, PATA-EC, initial agents and transfers all run early.
struct TinyPoet {
  std::uint64_t seed = 1;
  int iterations = 4;
  int capacity = 3;
  int training_steps_per_iteration = 1;
  int reproduce_every = 2;
  int transfer_every = 3;
  int children_per_parent = 1;
  int max_admitted = 1;
  double reproduction_threshold = -1e9;
  double mc_lower = -1e9;
  double mc_upper = 1e9;
};

inline poet::PoetConfig tiny_poet_config(const TinyPoet& t = {}) {
  poet::PoetConfig c;
  c.seed = t.seed;
  c.iterations = t.iterations;
  c.capacity = t.capacity;
  c.training_steps_per_iteration = t.training_steps_per_iteration;
  c.reproduce_every = t.reproduce_every;
  c.transfer_every = t.transfer_every;
  c.children_per_parent = t.children_per_parent;
  c.max_admitted = t.max_admitted;
  c.reproduction_threshold = t.reproduction_threshold;
  c.mc_lower = t.mc_lower;
  c.mc_upper = t.mc_upper;
  return c;
}

/// A run's metrics lines without their wall-clock timings: what equal runs must share.
inline std::vector<nlohmann::json> metrics_without_timings(const std::filesystem::path& dir) {
  auto lines = io::RunDirectory(dir).read_metrics();
  for (auto& line : lines) line.erase("timings_seconds");
  return lines;
}

}  // namespace roel::testing
