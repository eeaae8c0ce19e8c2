// Checkpoint integrity and crash safety: every checkpoint carries a manifest (SHA-256 and size of
// each file, library version, the run's configuration); a truncated, bit-flipped or mismatched
// checkpoint is refused with a clear error and nothing on disk changes; what a crash can leave
// behind (staging directories, half-removed checkpoints, temporary files, a torn metrics line, a
// checkpoint that `latest` does not name yet) never stops a resume, and the resumed run equals
// the uninterrupted one. One process writes a run directory at a time; a second is refused.
#include <doctest/doctest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <roel/envs/point_mass.hpp>
#include <roel/roel.hpp>
#include <roel/run/learner_run.hpp>
#include <stdexcept>

#include "support/disk_space.hpp"  // write(2) with a byte budget: a disk that fills on demand
#include "support/fixtures.hpp"

namespace fs = std::filesystem;

namespace {

using Learner = roel::rl::SacLearner<roel::envs::PointMass>;
using Poet = roel::poet::POET<roel::envs::PointMass, Learner, roel::poet::PataEc, roel::exec::SerialExecutor>;

fs::path fresh_dir(const std::string& name) { return roel::testing::scratch_dir("test_checkpoints", name); }

Learner tiny_learner(int hidden = 8) {
  roel::rl::SacLearnerConfig config;
  config.sac.actor_hidden = {hidden};
  config.sac.critic_hidden = {hidden};
  config.sac.batch_size = 16;
  config.collect_steps = 30;
  config.gradient_steps = 2;
  config.warmup_steps = 30;
  config.replay_capacity = 200;
  config.evaluation_episodes = 1;
  roel::Rng init(11);
  return Learner(config, init);
}

roel::poet::PoetConfig tiny_config(int iterations) {
  return roel::testing::tiny_poet_config({.seed = 3,
                                          .iterations = iterations,
                                          .capacity = 2,
                                          .transfer_every = 2,
                                          .reproduction_threshold = -10,
                                          .mc_lower = -10,
                                          .mc_upper = 10});
}

/// Every file under `dir` with its bytes: "nothing on disk changed" is equality of two of these.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) files[fs::relative(entry.path(), dir).string()] = roel::io::read_file(entry.path());
  return files;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

fs::path latest_checkpoint(const fs::path& run) {
  std::string name = roel::io::read_file(run / "checkpoints" / "latest");
  name.pop_back();
  return run / "checkpoints" / name;
}

/// A finished 3-iteration run in a fresh directory.
fs::path finished_run(const std::string& name, int iterations = 3) {
  roel::exec::SerialExecutor serial;
  const fs::path dir = fresh_dir(name);
  Poet poet(tiny_config(iterations), roel::envs::PointMassEncoding{}, tiny_learner(), serial);
  poet.run(dir);
  return dir;
}

/// Resuming `dir` fails with an Error containing `message`, and changes no file.
void check_refused(const fs::path& dir, const std::string& message, int hidden = 8) {
  const auto before = snapshot(dir);
  roel::exec::SerialExecutor serial;
  CHECK_THROWS_WITH_AS(Poet::resume(dir, tiny_learner(hidden), serial, 5), doctest::Contains(message.c_str()),
                       roel::Error);
  CHECK(snapshot(dir) == before);
}

std::vector<float> all_actor_parameters(const Poet& poet) {
  std::vector<float> out;
  for (const auto* list : {&poet.active(), &poet.archive()})
    for (const auto& p : *list) {
      const auto& theta = p.agent.sac().actor().parameters();
      out.insert(out.end(), theta.data(), theta.data() + theta.size());
    }
  return out;
}

std::vector<nlohmann::json> metrics_without_timings(const fs::path& dir) {
  auto lines = roel::io::RunDirectory(dir).read_metrics();
  for (auto& l : lines) l.erase("timings_seconds");
  return lines;
}

}  // namespace

TEST_CASE("SHA-256 matches the FIPS 180-4 test vectors") {
  CHECK(roel::io::sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(roel::io::sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(roel::io::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // Fed in pieces that straddle the 64-byte blocks: the same digest.
  const std::string million(1000000, 'a');
  roel::io::Sha256 hash;
  for (std::size_t i = 0; i < million.size(); i += 997) hash.update(std::string_view(million).substr(i, 997));
  CHECK(hash.hex_digest() == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST_CASE("a checkpoint's manifest records each file's size and SHA-256, the library version and the config") {
  const fs::path dir = finished_run("manifest");
  const fs::path checkpoint = latest_checkpoint(dir);
  CHECK(checkpoint.filename() == "iteration_000002");
  const auto manifest = nlohmann::json::parse(roel::io::read_file(checkpoint / "manifest.json"));
  CHECK(manifest["format"] == "roel.checkpoint");
  CHECK(manifest["library_version"] == roel::version);
  CHECK(manifest["iteration"] == 2);
  CHECK(manifest["config"] == roel::io::RunDirectory(dir).read_config());
  for (const char* file : {"state.json", "agents.safetensors"}) {
    const std::string bytes = roel::io::read_file(checkpoint / file);
    CHECK(manifest["files"][file]["bytes"] == bytes.size());
    CHECK(manifest["files"][file]["sha256"] == roel::io::sha256_hex(bytes));
  }
  // Two checkpoints are kept, both verifiable; nothing else is left in checkpoints/.
  roel::io::RunDirectory run(dir);
  CHECK(run.checkpoint_names() == std::vector<std::string>{"iteration_000001", "iteration_000002"});
  for (const auto& name : run.checkpoint_names()) CHECK_NOTHROW(run.read_checkpoint(name));
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "checkpoints")) ++entries;
  CHECK(entries == 3);  // two checkpoints and `latest`
}

TEST_CASE("a truncated checkpoint file is refused, naming the file, and nothing is overwritten") {
  const fs::path dir = finished_run("truncated");
  const fs::path agents = latest_checkpoint(dir) / "agents.safetensors";
  const std::string bytes = roel::io::read_file(agents);
  for (std::size_t keep : {std::size_t(0), std::size_t(7), bytes.size() / 2, bytes.size() - 1}) {
    CAPTURE(keep);
    write_bytes(agents, bytes.substr(0, keep));
    check_refused(dir, "agents.safetensors: " + std::to_string(keep) + " bytes, the manifest records");
  }
  write_bytes(agents, bytes);
  const fs::path state = latest_checkpoint(dir) / "state.json";
  write_bytes(state, roel::io::read_file(state).substr(0, 10));
  check_refused(dir, "state.json: 10 bytes");
}

TEST_CASE("a bit flip anywhere in a checkpoint file is refused by its SHA-256") {
  const fs::path dir = finished_run("bitflip");
  for (const char* file : {"agents.safetensors", "state.json"}) {
    const fs::path path = latest_checkpoint(dir) / file;
    const std::string original = roel::io::read_file(path);
    for (std::size_t at : {std::size_t(0), std::size_t(9), original.size() / 3, original.size() - 1}) {
      CAPTURE(file);
      CAPTURE(at);
      std::string flipped = original;
      flipped[at] = static_cast<char>(flipped[at] ^ 0x10);
      write_bytes(path, flipped);
      check_refused(dir, std::string(file) + ": SHA-256");
    }
    write_bytes(path, original);
  }
  // A damaged manifest is refused too.
  const fs::path manifest = latest_checkpoint(dir) / "manifest.json";
  const std::string text = roel::io::read_file(manifest);
  write_bytes(manifest, text.substr(0, text.size() / 2));
  check_refused(dir, "manifest.json: not valid JSON");
  fs::remove(manifest);
  check_refused(dir, "manifest.json: missing");
  write_bytes(manifest, text);
  roel::exec::SerialExecutor serial;
  CHECK_NOTHROW(Poet::resume(dir, tiny_learner(), serial, 5));
}

TEST_CASE("a checkpoint of another configuration is refused, naming the differing key") {
  const fs::path a = finished_run("config_a");
  // Edit the run's config after the fact: the checkpoints no longer belong to it.
  auto config = roel::io::RunDirectory(a).read_config();
  const std::string original = roel::io::read_file(a / "config.json");
  config["poet"]["mc_upper"] = 9.5;
  write_bytes(a / "config.json", config.dump(2));
  check_refused(a, "key 'poet.mc_upper': 9.5 here, 10.0 in the checkpoint");
  write_bytes(a / "config.json", original);

  // A checkpoint copied in from a run with another seed.
  roel::exec::SerialExecutor serial;
  const fs::path b = fresh_dir("config_b");
  auto other = tiny_config(3);
  other.seed = 4;
  Poet(other, roel::envs::PointMassEncoding{}, tiny_learner(), serial).run(b);
  fs::remove_all(latest_checkpoint(a));
  fs::copy(latest_checkpoint(b), latest_checkpoint(a), fs::copy_options::recursive);
  check_refused(a, "another configuration");
  check_refused(a, "key 'poet.seed': 3 here, 4 in the checkpoint");
}

TEST_CASE("a checkpoint of another library version is refused; another patch release is accepted") {
  const fs::path dir = finished_run("version");
  const fs::path path = latest_checkpoint(dir) / "manifest.json";
  const auto manifest = nlohmann::json::parse(roel::io::read_file(path));
  for (const char* version : {"0.2.0", "1.1.0", "0.0.9", "garbage"}) {
    CAPTURE(version);
    auto changed = manifest;
    changed["library_version"] = version;
    write_bytes(path, changed.dump());
    check_refused(dir, std::string("key 'library_version' = ") + version);
  }
  auto patch = manifest;
  patch["library_version"] = std::to_string(roel::version_major) + "." + std::to_string(roel::version_minor) + ".99";
  write_bytes(path, patch.dump());
  roel::exec::SerialExecutor serial;
  CHECK(Poet::resume(dir, tiny_learner(), serial, 5).iteration() == 3);
}

TEST_CASE("a checkpoint loaded into networks of other shapes is refused, naming the tensor") {
  const fs::path dir = finished_run("shapes");
  check_refused(dir, "pair0.sac.actor.0.weight", /*hidden=*/16);
}

TEST_CASE("resume verifies before it touches the metrics log") {
  const fs::path dir = finished_run("metrics_untouched");
  // A torn line from a crash is only dropped by a resume that goes ahead.
  {
    std::ofstream out(dir / "metrics.jsonl", std::ios::app);
    out << R"({"iteration": 3, "pai)";
  }
  const fs::path agents = latest_checkpoint(dir) / "agents.safetensors";
  const std::string bytes = roel::io::read_file(agents);
  write_bytes(agents, bytes.substr(1));
  check_refused(dir, "agents.safetensors");
  write_bytes(agents, bytes);
  roel::exec::SerialExecutor serial;
  auto resumed = Poet::resume(dir, tiny_learner(), serial, 4);
  const std::string log = roel::io::read_file(dir / "metrics.jsonl");
  CHECK(log.back() == '\n');
  CHECK(std::count(log.begin(), log.end(), '\n') == 3);
  resumed.run(dir);
  CHECK(roel::io::RunDirectory(dir).read_metrics().size() == 4);
}

TEST_CASE("a crash's leftovers are removed once resume has verified the checkpoint") {
  const fs::path dir = finished_run("leftovers", 2);
  const fs::path checkpoints = dir / "checkpoints";
  // What a kill can leave: a staging directory, a checkpoint half-way through its removal, and
  // temporary files of atomic writes.
  fs::create_directories(checkpoints / ".iteration_000002.staging");
  write_bytes(checkpoints / ".iteration_000002.staging" / "agents.safetensors", "half");
  fs::create_directories(checkpoints / ".iteration_000000.removing");
  write_bytes(checkpoints / ".latest.tmp.Ab12Cd", "iteration_0000");
  write_bytes(dir / ".metrics.jsonl.tmp.Zz99Yy", "{\"iter");
  roel::exec::SerialExecutor serial;
  auto resumed = Poet::resume(dir, tiny_learner(), serial, 3);
  CHECK(resumed.iteration() == 2);
  CHECK_FALSE(fs::exists(checkpoints / ".iteration_000000.removing"));  // gone before any write
  resumed.run(dir);
  CHECK_FALSE(fs::exists(checkpoints / ".iteration_000002.staging"));
  CHECK_FALSE(fs::exists(checkpoints / ".iteration_000000.removing"));
  CHECK_FALSE(fs::exists(checkpoints / ".latest.tmp.Ab12Cd"));
  CHECK_FALSE(fs::exists(dir / ".metrics.jsonl.tmp.Zz99Yy"));
  CHECK(roel::io::RunDirectory(dir).checkpoint_names() ==
        std::vector<std::string>{"iteration_000001", "iteration_000002"});
}

TEST_CASE("a checkpoint that `latest` does not name yet is redone, and the run equals the straight one") {
  // A crash between moving a checkpoint into place and updating `latest`.
  const fs::path straight = finished_run("straight", 3);
  const fs::path split = finished_run("split", 3);
  write_bytes(split / "checkpoints" / "latest", "iteration_000001\n");
  roel::exec::SerialExecutor serial;
  auto resumed = Poet::resume(split, tiny_learner(), serial, 3);
  CHECK(resumed.iteration() == 2);
  resumed.run(split);
  auto reference = Poet::resume(straight, tiny_learner(), serial, 3);
  CHECK(all_actor_parameters(resumed) == all_actor_parameters(reference));
  CHECK(roel::io::read_file(latest_checkpoint(split) / "agents.safetensors") ==
        roel::io::read_file(latest_checkpoint(straight) / "agents.safetensors"));
  CHECK(metrics_without_timings(split) == metrics_without_timings(straight));
}

TEST_CASE("a run stopped before its first checkpoint resumes from the start and equals the straight run") {
  const fs::path straight = finished_run("first_straight", 2);
  const fs::path early = fresh_dir("first_early");
  // What a kill during the first iteration leaves: config.json, maybe a metrics line, no checkpoint.
  roel::io::RunDirectory(early).create(roel::io::RunDirectory(straight).read_config());
  roel::io::RunDirectory(early).append_metrics({{"iteration", 0}});
  roel::exec::SerialExecutor serial;
  auto resumed = Poet::resume(early, tiny_learner(), serial);
  CHECK(resumed.iteration() == 0);
  resumed.run(early);
  CHECK(roel::io::read_file(latest_checkpoint(early) / "agents.safetensors") ==
        roel::io::read_file(latest_checkpoint(straight) / "agents.safetensors"));
  CHECK(metrics_without_timings(early) == metrics_without_timings(straight));
  // A directory without a run is refused with a clear message.
  const fs::path empty = fresh_dir("first_empty");
  fs::create_directories(empty);
  CHECK_THROWS_WITH_AS(Poet::resume(empty, tiny_learner(), serial), doctest::Contains("holds no run to resume"),
                       roel::Error);
}

TEST_CASE("the metrics reader skips a torn last line and a damaged line without hiding later lines") {
  const fs::path dir = fresh_dir("metrics_reader");
  fs::create_directories(dir);
  roel::io::RunDirectory run(dir);
  write_bytes(run.metrics_path(),
              "{\"iteration\": 0}\n{\"itera\x01tion\": 1\n{\"iteration\": 2}\n{\"iteration\": 3, \"x\"");
  const auto lines = run.read_metrics();
  REQUIRE(lines.size() == 2);
  CHECK(lines[0]["iteration"] == 0);
  CHECK(lines[1]["iteration"] == 2);
  // Truncation for a resume drops later iterations and the torn tail, and keeps the damaged
  // line byte for byte (it may be the only copy of something a user wants).
  run.truncate_metrics_after(2);
  CHECK(roel::io::read_file(run.metrics_path()) == "{\"iteration\": 0}\n{\"itera\x01tion\": 1\n{\"iteration\": 2}\n");
  run.truncate_metrics_after(0);
  CHECK(roel::io::read_file(run.metrics_path()) == "{\"iteration\": 0}\n{\"itera\x01tion\": 1\n");
}

namespace {

/// PointMass that stops the process's work (throws) after a given number of steps: a kill in
/// the middle of a DADS training step, as far as the run directory can tell.
struct StoppingPointMass : roel::envs::PointMass {
  using roel::envs::PointMass::PointMass;
  long steps_left = -1;  ///< < 0: never stop
  roel::StepResult step(roel::ConstVectorRef action) {
    if (steps_left == 0) throw std::runtime_error("stopped");
    if (steps_left > 0) --steps_left;
    return roel::envs::PointMass::step(action);
  }
};

using DadsRun = roel::run::LearnerRun<StoppingPointMass, roel::dads::DadsLearner<StoppingPointMass>>;

roel::dads::DadsLearner<StoppingPointMass> tiny_dads_learner() {
  roel::Rng init(4);
  auto c = roel::testing::tiny_dads_config();
  c.initial_collect_steps = 30;
  return roel::dads::DadsLearner<StoppingPointMass>(c, roel::dads::DiscreteUniformPrior(3), init);
}

}  // namespace

TEST_CASE("a single-learner run stopped in the middle of a step resumes to the uninterrupted run") {
  // 7 DADS steps of 60 environment steps in chunks of 3; PointMass episodes last 100 steps, so
  // episodes run across steps and the stops fall inside episodes and inside chunks.
  const roel::run::LearnerRunConfig config{9, 7, 3};
  const auto straight_dir = fresh_dir("learner_run_straight");
  {
    auto run = DadsRun::create(straight_dir, config, tiny_dads_learner());
    StoppingPointMass env(roel::envs::PointMassEncoding{}, 0);
    run.run(env);
    CHECK(run.steps_done() == 7);
  }
  const auto parts_dir = fresh_dir("learner_run_parts");
  DadsRun::create(parts_dir, config, tiny_dads_learner());
  int stops = 0;
  for (long after : {150L, 200L, 190L, 1000L}) {  // environment steps until the stop, per session
    auto run = DadsRun::resume(parts_dir, tiny_dads_learner());
    const int before = run.steps_done();
    StoppingPointMass env(roel::envs::PointMassEncoding{}, 0);
    env.steps_left = after;
    try {
      run.run(env);
    } catch (const std::runtime_error& e) {
      REQUIRE(std::string(e.what()) == "stopped");  // the scripted stop, not an error of the run's own
      ++stops;
      // Every step finished before the stop was checkpointed (a session's budget also pays for
      // rebuilding the episode in progress, at most 100 steps, and the first step collects 30
      // more): at least ⌊(after − 130) / 60⌋ + … steps; here each session keeps ≥ 1.
      const auto resumed = DadsRun::resume(parts_dir, tiny_dads_learner());
      CHECK(resumed.steps_done() >= before + 1);
      CHECK(resumed.steps_done() < 7);
    }
  }
  CHECK(stops == 3);  // the last session ran to the end
  auto a = roel::io::RunDirectory(straight_dir).read_latest_checkpoint();
  auto b = roel::io::RunDirectory(parts_dir).read_latest_checkpoint();
  REQUIRE(a);
  REQUIRE(b);
  CHECK(a->state == b->state);
  CHECK(roel::io::serialize_safetensors(a->agents) == roel::io::serialize_safetensors(b->agents));
  CHECK(roel::io::RunDirectory(straight_dir).read_metrics() == roel::io::RunDirectory(parts_dir).read_metrics());
  CHECK(roel::io::RunDirectory(parts_dir).read_metrics().size() == 3);  // chunks ending at 3, 6, 7
}

namespace {
/// Another process that holds `dir`'s writer lock as a roel process would (flock on
/// <dir>/.lock, its pid inside) until it is killed. Only system calls after the fork.
pid_t hold_lock_in_child(const fs::path& dir) {
  const std::string path = (dir / ".lock").string();
  int ready[2];
  REQUIRE(::pipe(ready) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT, 0644);
    if (fd < 0 || ::flock(fd, LOCK_EX) != 0) ::_exit(1);
    char pid[32];
    const int n = std::snprintf(pid, sizeof pid, "%d\n", static_cast<int>(::getpid()));
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid, static_cast<std::size_t>(n), 0) != n) ::_exit(1);
    if (::write(ready[1], "x", 1) != 1) ::_exit(1);
    for (;;) ::pause();
  }
  ::close(ready[1]);
  char c = 0;
  REQUIRE(::read(ready[0], &c, 1) == 1);
  ::close(ready[0]);
  return child;
}
}  // namespace

TEST_CASE("a second writer of a run directory is refused at once and changes nothing; a kill -9 leaves no stale lock") {
  const fs::path dir = finished_run("two_writers", 2);
  const pid_t holder = hold_lock_in_child(dir);
  const auto before = snapshot(dir);
  const std::string message = "another process (pid " + std::to_string(holder) + ") is writing this run";
  roel::exec::SerialExecutor serial;
  CHECK_THROWS_WITH_AS(Poet::resume(dir, tiny_learner(), serial, 4), doctest::Contains(message.c_str()), roel::Error);
  CHECK(snapshot(dir) == before);
  // A new run there, and a single-learner run, meet the same lock.
  Poet fresh(tiny_config(2), roel::envs::PointMassEncoding{}, tiny_learner(), serial);
  CHECK_THROWS_WITH_AS(fresh.run(dir), doctest::Contains(message.c_str()), roel::Error);
  CHECK_THROWS_WITH_AS(DadsRun::create(dir, {9, 2, 1}, tiny_dads_learner()), doctest::Contains(message.c_str()),
                       roel::Error);
  CHECK(snapshot(dir) == before);
  // The kernel drops the lock with its process, however it dies.
  ::kill(holder, SIGKILL);
  int status = 0;
  REQUIRE(::waitpid(holder, &status, 0) == holder);
  CHECK(WIFSIGNALED(status));
  auto resumed = Poet::resume(dir, tiny_learner(), serial, 3);
  // Inside one process the lock is taken once: the resumed object writes, a second opener waits its turn.
  CHECK_THROWS_WITH_AS(Poet::resume(dir, tiny_learner(), serial, 3),
                       doctest::Contains(("pid " + std::to_string(::getpid())).c_str()), roel::Error);
  resumed.run(dir);
  CHECK(resumed.iteration() == 3);
  CHECK(Poet::resume(dir, tiny_learner(), serial, 3).iteration() == 3);  // released when run() returned
}

TEST_CASE("a run directory that cannot be written is refused with a clear error") {
  if (::geteuid() == 0) {
    // root writes anywhere; a path under a regular file cannot be a directory for anyone.
    const fs::path file = fresh_dir("not_a_dir");
    write_bytes(file, "a file");
    roel::exec::SerialExecutor serial;
    Poet poet(tiny_config(1), roel::envs::PointMassEncoding{}, tiny_learner(), serial);
    CHECK_THROWS_WITH_AS(poet.run(file / "run"), doctest::Contains("cannot create the run directory"), roel::Error);
    fs::remove(file);
    return;
  }
  const fs::path dir = fresh_dir("read_only");
  fs::create_directories(dir);
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
  roel::exec::SerialExecutor serial;
  Poet poet(tiny_config(1), roel::envs::PointMassEncoding{}, tiny_learner(), serial);
  CHECK_THROWS_WITH_AS(poet.run(dir), doctest::Contains("cannot write here"), roel::Error);
  fs::permissions(dir, fs::perms::owner_all);
}

TEST_CASE(
    "the disk fills during a checkpoint, or during a metrics write: a clear error, the last checkpoint intact, and resume once space is back") {
  const fs::path straight = finished_run("full_straight", 4);
  // The size of the metrics line iteration 2 appends (±the digits of its timings).
  std::ifstream lines(straight / "metrics.jsonl");
  std::string line;
  for (int i = 0; i <= 2; ++i) std::getline(lines, line);
  const long long line_bytes = static_cast<long long>(line.size()) + 1;
  const long long checkpoint_bytes =
      static_cast<long long>(fs::file_size(latest_checkpoint(straight) / "agents.safetensors"));
  REQUIRE(checkpoint_bytes > line_bytes + 400);
  struct Case {
    const char* fills_during;
    long long free_bytes;
    const char* message;
  };
  for (const Case& c :
       {Case{"checkpoint", line_bytes + 200, "agents.safetensors: write failed: No space left on device"},
        Case{"metrics write", line_bytes / 2, "metrics.jsonl: write failed: No space left on device"}}) {
    CAPTURE(c.fills_during);
    const fs::path run = finished_run(std::string("full_") + (c.free_bytes > line_bytes ? "checkpoint" : "metrics"), 2);
    const fs::path last_good = latest_checkpoint(run);
    const auto checkpoint_before = snapshot(last_good);
    roel::exec::SerialExecutor serial;
    {
      auto resumed = Poet::resume(run, tiny_learner(), serial, 4);
      const roel::testing::DiskSpace disk(c.free_bytes);  // fills while iteration 2 is written
      CHECK_THROWS_WITH_AS(resumed.run(run), doctest::Contains(c.message), roel::Error);
      CHECK(disk.refused() >= 1);  // the disk really was full: the write was refused, not skipped
    }
    // The last complete checkpoint is untouched and still the one `latest` names; the failed
    // one never became a checkpoint.
    CHECK(latest_checkpoint(run) == last_good);
    CHECK(snapshot(last_good) == checkpoint_before);
    CHECK(roel::io::RunDirectory(run).checkpoint_names().back() == last_good.filename().string());
    // Space back: the resume clears what the failure left and ends equal to the straight run.
    auto resumed = Poet::resume(run, tiny_learner(), serial, 4);
    CHECK(resumed.iteration() == 2);
    resumed.run(run);
    CHECK(roel::io::read_file(latest_checkpoint(run) / "agents.safetensors") ==
          roel::io::read_file(latest_checkpoint(straight) / "agents.safetensors"));
    CHECK(metrics_without_timings(run) == metrics_without_timings(straight));
    for (const auto& entry : fs::recursive_directory_iterator(run))
      CHECK(entry.path().filename().string().find(".tmp.") == std::string::npos);
  }
}
