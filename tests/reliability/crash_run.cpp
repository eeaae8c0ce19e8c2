// roel_crash_run — a small ROEL run (POET + DADS on PointMass) for the kill -9 test: each
// iteration trains real DADS agents (SAC, skill dynamics, replay buffers), reproduces, transfers
// and writes a checkpoint in well under a second, so kills land in every phase of the loop.
//
//   roel_crash_run --run-dir DIR [--iterations N] [--resume]   run, or continue a run
//   roel_crash_run --check DIR                                 every checkpoint verifies and
//                                                              loads; metrics parse
//   roel_crash_run --compare DIR REFERENCE                     DIR's final checkpoint and
//                                                              metrics equal REFERENCE's
//   roel_crash_run --run-dir DIR --iterations N --growth K     a run that prints, every K
//                                                              iterations, one JSON line of
//                                                              what grows (tests/reliability/growth.sh)
// Exit code 0 on success, 1 when --check/--compare find a difference, 2 on roel::Error.
#include <unistd.h>

#include <malloc.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <roel/envs/point_mass.hpp>
#include <roel/roel.hpp>

#include "support/fixtures.hpp"

namespace {

using Learner = roel::dads::DadsLearner<roel::envs::PointMass>;
using Poet = roel::poet::POET<roel::envs::PointMass, Learner, roel::poet::PataEc, roel::exec::SerialExecutor>;

Learner initial_agent() {
  roel::Rng init = roel::Rng::stream(7, {0}, roel::Purpose::initialization);
  return Learner(roel::testing::tiny_dads_config({.hidden = {32}, .replay_capacity = 300}),
                 roel::dads::DiscreteUniformPrior(4), init);
}

roel::poet::PoetConfig config(int iterations) {
  return roel::testing::tiny_poet_config({.seed = 7, .iterations = iterations});
}

int check(const std::filesystem::path& dir) {
  roel::io::RunDirectory run(dir);
  const auto names = run.checkpoint_names();
  roel::exec::SerialExecutor serial;
  for (const auto& name : names) {
    const auto checkpoint = run.read_checkpoint(name);  // verifies sizes and SHA-256
    (void)checkpoint;
  }
  if (!names.empty()) Poet::resume(dir, initial_agent(), serial);  // the latest loads into agents
  const auto lines = run.read_metrics();
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (lines[i].value("iteration", -1) != static_cast<int>(i)) {
      std::fprintf(stderr, "check: %s: metrics line %zu is of iteration %d\n", dir.c_str(), i,
                   lines[i].value("iteration", -1));
      return 1;
    }
  std::printf("check: %zu checkpoints verified, %zu metrics lines\n", names.size(), lines.size());
  return 0;
}

int compare(const std::filesystem::path& dir, const std::filesystem::path& reference) {
  roel::io::RunDirectory a(dir), b(reference);
  const auto names_a = a.checkpoint_names(), names_b = b.checkpoint_names();
  if (names_a != names_b || names_a.empty()) {
    std::fprintf(stderr, "compare: checkpoints differ\n");
    return 1;
  }
  for (const auto& name : names_a)
    for (const char* file : {"state.json", "agents.safetensors"})
      if (roel::io::read_file(a.checkpoints() / name / file) != roel::io::read_file(b.checkpoints() / name / file)) {
        std::fprintf(stderr, "compare: %s/%s differs from the uninterrupted run\n", name.c_str(), file);
        return 1;
      }
  if (roel::testing::metrics_without_timings(dir) != roel::testing::metrics_without_timings(reference)) {
    std::fprintf(stderr, "compare: metrics differ from the uninterrupted run\n");
    return 1;
  }
  std::printf("compare: final checkpoints and %zu metrics lines equal the uninterrupted run\n",
              a.read_metrics().size());
  return 0;
}

/// Resident set size of this process in KiB (/proc/self/statm: pages).
long resident_kib() {
  std::ifstream statm("/proc/self/statm");
  long size = 0, resident = 0;
  statm >> size >> resident;
  return resident * (::sysconf(_SC_PAGESIZE) / 1024);
}

std::uintmax_t bytes_under(const std::filesystem::path& dir) {
  std::uintmax_t total = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) total += entry.file_size();
  return total;
}

/// Bytes malloc has handed out and not had back (glibc's mallinfo2: small blocks in use plus
/// mmapped ones) — what the program holds, apart from what freed memory the heap keeps.
std::uintmax_t heap_in_use_kib() {
  const struct mallinfo2 m = mallinfo2();
  return (m.uordblks + m.hblkhd) / 1024;
}

/// One line of what a long run grows: pairs, memory, and the run directory by part.
nlohmann::json growth_line(const Poet& poet, const std::filesystem::path& dir) {
  const roel::io::RunDirectory run(dir);
  const auto names = run.checkpoint_names();
  const std::filesystem::path last = run.checkpoints() / names.back();
  return {{"iteration", poet.iteration()},
          {"active", poet.active().size()},
          {"archived", poet.archive().size()},
          {"rss_kib", resident_kib()},
          {"heap_in_use_kib", heap_in_use_kib()},
          {"run_dir_bytes", bytes_under(dir)},
          {"checkpoints_kept", names.size()},
          {"checkpoint_bytes", bytes_under(last)},
          {"metrics_bytes", std::filesystem::file_size(run.metrics_path())}};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.size() == 2 && args[0] == "--check") return check(args[1]);
    if (args.size() == 3 && args[0] == "--compare") return compare(args[1], args[2]);
    std::string run_dir;
    int iterations = 30;
    int growth_every = 0;
    bool resume = false;
    for (std::size_t i = 0; i < args.size(); ++i) {
      if (args[i] == "--run-dir" && i + 1 < args.size())
        run_dir = args[++i];
      else if (args[i] == "--iterations" && i + 1 < args.size())
        iterations = std::stoi(args[++i]);
      else if (args[i] == "--resume")
        resume = true;
      else if (args[i] == "--growth" && i + 1 < args.size())
        growth_every = std::stoi(args[++i]);
      else {
        std::fprintf(
            stderr,
            "usage: roel_crash_run --run-dir DIR [--iterations N] [--resume] [--growth K] | --check DIR | --compare DIR REFERENCE\n");
        return 2;
      }
    }
    if (run_dir.empty()) throw roel::Error("--run-dir is required");
    roel::exec::SerialExecutor serial;
    auto poet = resume ? Poet::resume(run_dir, initial_agent(), serial, iterations)
                       : Poet(config(iterations), roel::envs::PointMassEncoding{}, initial_agent(), serial);
    if (growth_every > 0)
      poet.run(run_dir, nlohmann::json::object(), [&](const nlohmann::json&) {
        if (poet.iteration() % growth_every == 0) std::printf("%s\n", growth_line(poet, run_dir).dump().c_str());
        std::fflush(stdout);
      });
    else
      poet.run(run_dir);
  } catch (const roel::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
