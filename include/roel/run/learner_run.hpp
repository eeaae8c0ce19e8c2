#pragma once
/// LearnerRun<Env, Agent> — the lifecycle of a run of one learner on one environment (the DADS
/// and DADS-DR baselines; SAC): create, resume, train, metrics and checkpoints, in the same
/// run-directory format as a POET run (io/run_directory.hpp), so `RunDirectory` tools, the
/// checkpoint checks and the command's readers work on both.
///
/// Training runs in chunks of `chunk` training steps. A chunk draws from its own stream
/// Rng::stream(seed, {steps done}, training) and starts fresh episodes — as a POET iteration
/// trains a pair — unless `episodes_span_chunks` (SAC's learning curve: an episode goes on
/// across the chunk boundary, as if no one had looked). A chunk may end with an evaluation
/// (`set_chunk_evaluation`) whose record joins the chunk's metrics line. Checkpoints come after
/// every step (by default): a resumed run equals an uninterrupted one, bit for bit, wherever it
/// stopped.
///
/// config.json holds `extra` (what a program needs to rebuild its agent) and, under "run", the
/// LearnerRunConfig; metrics.jsonl one line per chunk: `iteration` = `steps_done`, the agent's
/// `environment_steps` when it has them, the mean over the chunk's steps of every number the
/// step reports hold (`Agent::train_step(env, rng).to_json()`), and the reports themselves.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/settings.hpp"
#include "roel/io/directory_lock.hpp"
#include "roel/io/run_directory.hpp"
#include "roel/io/safetensors.hpp"

namespace roel::run {

struct LearnerRunConfig {
  std::uint64_t seed = 0;
  int steps = 5600;  ///< training steps in all (paper A.2: the baselines' 5600)
  int chunk = 40;    ///< steps per chunk: fresh episodes, own stream, a checkpoint (a POET iteration's 40)
  bool episodes_span_chunks = false;  ///< true: a chunk continues the episode under way instead of starting anew

  template <class F>
  static void for_each_setting(F&& f) {
    f("seed", &LearnerRunConfig::seed, "master seed");
    f("steps", &LearnerRunConfig::steps, "training steps in all");
    f("chunk", &LearnerRunConfig::chunk, "training steps per chunk: fresh episodes, own stream, a metrics line");
    // Runs made before it existed lack it: they read as false.
    f("episodes_span_chunks", &LearnerRunConfig::episodes_span_chunks, "an episode goes on across chunk boundaries");
  }
  static constexpr const char* settings_name = "single-learner run";

  void validate(const std::string& where = "LearnerRunConfig") const {
    if (steps <= 0) throw Error::invalid(where, "steps", steps, "a positive number of training steps");
    if (chunk <= 0) throw Error::invalid(where, "chunk", chunk, "a positive number of training steps");
  }
  nlohmann::json to_json() const { return settings_to_json(*this); }
  static LearnerRunConfig from_json(const nlohmann::json& j, const std::string& where) {
    return settings_from_json<LearnerRunConfig>(j, where, "run");
  }
};

/// @tparam Env the environment the learner trains on (one object for the whole run)
/// @tparam Agent a learner with `train_step(Env&, Rng&)` returning a report with `to_json()`,
///         `end_episode()` through `agent()` or itself, and `save`/`load` (the Learner seam)
template <class Env, class Agent>
class LearnerRun {
 public:
  /// A new run in `dir` (refused if it already holds one).
  static LearnerRun create(const std::filesystem::path& dir, LearnerRunConfig config, Agent agent,
                           nlohmann::json extra = nlohmann::json::object()) {
    config.validate();
    auto lock = std::make_shared<io::DirectoryLock>(dir);  // one writer per run directory
    io::RunDirectory run(dir);
    if (!extra.is_object()) extra = nlohmann::json::object();
    extra["run"] = config.to_json();
    run.create(extra);
    LearnerRun created(std::move(run), config, std::move(agent), 0);
    created.lock_ = std::move(lock);
    return created;
  }

  /// Continues the run in `dir` from its latest checkpoint (verified before anything changes);
  /// `steps` > 0 extends or shortens its length. `agent_template` must be built as the run's
  /// agent was (from its config.json).
  static LearnerRun resume(const std::filesystem::path& dir, Agent agent_template, int steps = 0) {
    io::RunDirectory run(dir);
    if (!std::filesystem::exists(run.config_path()))
      throw Error(dir.string() + ": holds no run to resume (no config.json); start a new run there");
    // Before anything is read to change: a second process must leave the run as it is.
    auto lock = std::make_shared<io::DirectoryLock>(dir);
    const nlohmann::json stored = run.read_config();
    const std::string where = run.config_path().string();
    if (!stored.contains("run")) throw Error(where + ": no 'run' settings (not a single-learner run)");
    LearnerRunConfig config = LearnerRunConfig::from_json(stored.at("run"), where);
    if (steps < 0)
      throw Error::invalid(dir.string(), "steps", steps, "a positive number of training steps (0 keeps the run's own)");
    if (steps > 0) config.steps = steps;
    int done = 0;
    std::optional<Chunk> chunk;
    if (const auto checkpoint = run.read_latest_checkpoint()) {
      agent_template.load(checkpoint->agents, "agent");
      try {
        done = checkpoint->state.at("steps_done").get<int>();
        if (const auto c = checkpoint->state.find("chunk"); c != checkpoint->state.end()) {
          chunk = Chunk{c->at("start").get<int>(), Rng{}, c->at("reports")};
          chunk->rng.set_state(rng_state_from_json(c->at("rng")));
        }
      } catch (const nlohmann::json::exception& e) {
        throw Error((checkpoint->directory / "state.json").string() + ": malformed: " + e.what());
      }
    }
    run.truncate_metrics_after(done);
    run.remove_leftovers();
    LearnerRun resumed(std::move(run), config, std::move(agent_template), done, std::move(chunk));
    resumed.lock_ = std::move(lock);
    return resumed;
  }

  const LearnerRunConfig& config() const noexcept { return config_; }
  const io::RunDirectory& directory() const noexcept { return run_; }
  int steps_done() const noexcept { return done_; }
  bool finished() const noexcept { return done_ >= config_.steps; }
  Agent& agent() noexcept { return agent_; }
  const Agent& agent() const noexcept { return agent_; }

  /// What a chunk's end adds to its metrics line: `evaluate(agent, steps_done)` returns a
  /// record stored under "evaluation". It runs before the line is written and the checkpoint
  /// taken, so a resumed run writes the same line; it must draw from its own stream (e.g.
  /// Rng::stream(seed, {steps_done}, Purpose::evaluation)); it sees the agent const.
  void set_chunk_evaluation(std::function<nlohmann::json(const Agent&, int steps_done)> evaluate) {
    evaluate_ = std::move(evaluate);
  }

  /// Trains chunk by chunk to `config().steps`; after each chunk appends its metrics line,
  /// writes the checkpoint, then calls `on_chunk(line)`. Inside a chunk a checkpoint is also
  /// written every `checkpoint_every` steps (0: only at chunk ends), holding the chunk's stream,
  /// its step reports so far and the agent's episode in progress: a stop anywhere loses at
  /// most the training step under way, and the resumed run equals the uninterrupted one.
  void run(Env& env, const std::function<void(const nlohmann::json&)>& on_chunk = {}, int checkpoint_every = 1) {
    const io::WritingScope writing(lock_, run_.root());  // one writer per run directory
    while (done_ < config_.steps) {
      if (!chunk_) {
        chunk_ = Chunk{done_, Rng::stream(config_.seed, {static_cast<std::uint64_t>(done_)}, Purpose::training),
                       nlohmann::json::array()};
        if (!config_.episodes_span_chunks) end_episode();
      }
      const int end = std::min(chunk_->start + config_.chunk, config_.steps);
      while (done_ < end) {
        chunk_->reports.push_back(agent_.train_step(env, chunk_->rng).to_json());
        ++done_;
        if (done_ < end && checkpoint_every > 0 && (done_ - chunk_->start) % checkpoint_every == 0)
          checkpoint(
              {{"steps_done", done_},
               {"chunk",
                {{"start", chunk_->start}, {"rng", to_json(chunk_->rng.state())}, {"reports", chunk_->reports}}}});
      }
      nlohmann::json line = chunk_line(chunk_->reports);
      chunk_.reset();
      if (evaluate_) line["evaluation"] = evaluate_(agent_, done_);
      run_.append_metrics(line);
      checkpoint({{"steps_done", done_}});
      if (on_chunk) on_chunk(line);
    }
  }

 private:
  /// The chunk under way: where it started, its stream, the reports of its steps so far.
  struct Chunk {
    int start = 0;
    Rng rng;
    nlohmann::json reports;
  };

  LearnerRun(io::RunDirectory run, LearnerRunConfig config, Agent agent, int done, std::optional<Chunk> chunk = {})
      : run_(std::move(run)), config_(config), agent_(std::move(agent)), done_(done), chunk_(std::move(chunk)) {}

  void checkpoint(const nlohmann::json& state) const {
    io::TensorFile agents;
    agent_.save(agents, "agent");
    run_.write_checkpoint(done_, state, agents);
  }

  /// A chunk's metrics line: steps done, environment steps, the mean of every number the step
  /// reports hold, the reports, and the numerical faults rolled back from.
  nlohmann::json chunk_line(const nlohmann::json& reports) {
    nlohmann::json line{{"iteration", done_}, {"steps_done", done_}};
    if constexpr (requires(const Agent& a) { a.agent().environment_steps(); })
      line["environment_steps"] = agent_.agent().environment_steps();
    else if constexpr (requires(const Agent& a) { a.environment_steps(); })
      line["environment_steps"] = agent_.environment_steps();
    // Every key any step reported (a SAC step reports losses only once updates began), except
    // the line's own counters.
    std::vector<std::string> keys;
    for (const auto& r : reports)
      for (auto it = r.begin(); it != r.end(); ++it)
        if (!line.contains(it.key()) && std::find(keys.begin(), keys.end(), it.key()) == keys.end())
          keys.push_back(it.key());
    for (const auto& key : keys) {
      double sum = 0.0;
      int count = 0;
      for (const auto& r : reports)
        if (r.contains(key) && r[key].is_number()) {
          sum += r[key].get<double>();
          ++count;
        }
      if (count > 0) line[key] = sum / count;
    }
    line["steps"] = reports;
    if constexpr (requires(Agent & a) { a.take_numerical_faults(); }) {
      nlohmann::json faults = nlohmann::json::array();
      for (const auto& fault : agent_.take_numerical_faults()) faults.push_back(fault.to_json());
      if (!faults.empty()) line["numerical_faults"] = faults;
    }
    return line;
  }

  void end_episode() {
    if constexpr (requires(Agent & a) { a.agent().end_episode(); })
      agent_.agent().end_episode();
    else
      agent_.end_episode();
  }

  io::RunDirectory run_;
  std::shared_ptr<io::DirectoryLock> lock_;  ///< from create()/resume() to the end of run()
  LearnerRunConfig config_;
  Agent agent_;
  int done_ = 0;
  std::optional<Chunk> chunk_;
  std::function<nlohmann::json(const Agent&, int)> evaluate_;
};

}  // namespace roel::run
