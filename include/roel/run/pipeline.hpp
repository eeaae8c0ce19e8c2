#pragma once
/// Pipeline — a sequence of named stages run in one directory, resumable in pieces of any
/// length: running it again skips the stages that are done and continues the current one
/// (which resumes from its own checkpoints).
///
///   DIR/pipeline.json              the pipeline's configuration (refused if it differs) and,
///                                  per stage, its state and accumulated wall time
///   DIR/<stage>/                   the stage's working directory (its run, checkpoints)
///   DIR/<stage>/final/             its final outputs: small, and all that later stages read,
///                                  so a later stage can run elsewhere from them alone
///   DIR/<stage>/final/stage.json   written last, atomically: the stage is done
///
/// Progress and the ETA cover the whole pipeline: each stage has an estimated cost in work
/// units (e.g. DADS training steps), the rate is measured in this session from the units done,
/// and the ETA is the remaining units at that rate.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/json.hpp"
#include "roel/io/atomic_file.hpp"
#include "roel/io/directory_lock.hpp"
#include "roel/version.hpp"

namespace roel::run {

class Pipeline;

/// What a running stage sees: its directories, the other stages' final outputs, and a way to
/// report progress in its own units.
class StageContext {
 public:
  const std::string& name() const noexcept { return name_; }
  std::filesystem::path directory() const { return root_ / name_; }
  std::filesystem::path final_directory() const { return root_ / name_ / "final"; }
  /// Another stage's final outputs (it is done: stages run in order).
  std::filesystem::path final_of(const std::string& stage) const { return root_ / stage / "final"; }
  /// `done` of `total` units of this stage; `status` is shown beside the pipeline's ETA.
  void progress(double done, double total, const std::string& status) const { report_(done, total, status); }

 private:
  friend class Pipeline;
  std::filesystem::path root_;
  std::string name_;
  std::function<void(double, double, const std::string&)> report_;
};

struct Stage {
  std::string name;
  double units = 1.0;  ///< estimated cost, in the pipeline's common unit
  std::string unit_name = "units";
  /// Runs (or resumes) the stage; must write its final outputs into ctx.final_directory().
  /// Returns a JSON summary stored in stage.json.
  std::function<nlohmann::json(const StageContext&)> run;
};

class Pipeline {
 public:
  /// `config` identifies the pipeline's work: a directory holding a pipeline with another
  /// configuration is refused (name the difference), so no stage mixes two experiments.
  Pipeline(std::filesystem::path root, nlohmann::json config) : root_(std::move(root)), config_(std::move(config)) {}

  void add(Stage stage) { stages_.push_back(std::move(stage)); }

  std::filesystem::path state_path() const { return root_ / "pipeline.json"; }
  static bool stage_done(const std::filesystem::path& root, const std::string& name) {
    return std::filesystem::exists(root / name / "final" / "stage.json");
  }

  /// Runs every stage not done, in order. Returns when all are done.
  void run() {
    const io::DirectoryLock lock(root_);  // one pipeline per experiment directory
    nlohmann::json state = load_state();
    const auto session_start = std::chrono::steady_clock::now();
    double total_units = 0.0;
    for (const auto& s : stages_) total_units += s.units;
    double units_before = 0.0;   // units of the stages before the current one
    double session_units = 0.0;  // units progressed in this session
    for (const auto& stage : stages_) {
      if (stage_done(root_, stage.name)) {
        units_before += stage.units;
        continue;
      }
      auto& entry = state["stages"][stage.name];
      if (!entry.is_object()) entry = {{"wall_seconds", 0.0}, {"sessions", 0}};
      entry["state"] = "running";
      entry["sessions"] = entry.value("sessions", 0) + 1;
      entry["library_version"] = roel::version;
      save_state(state);
      const double wall_before = entry.value("wall_seconds", 0.0);
      const auto stage_start = std::chrono::steady_clock::now();
      double first_done = -1.0, last_print = -1e9;
      StageContext ctx;
      ctx.root_ = root_;
      ctx.name_ = stage.name;
      ctx.report_ = [&](double done, double total, const std::string& status) {
        const double fraction = total > 0 ? std::min(1.0, done / total) : 0.0;
        if (first_done < 0) first_done = fraction;
        const double stage_units = stage.units * fraction;
        session_units = stage.units * (fraction - first_done);
        const double elapsed = seconds_since(session_start);
        const double overall = (units_before + stage_units) / total_units;
        const double rate = session_units > 0 ? elapsed / session_units : 0.0;
        const double eta = rate * (total_units - units_before - stage_units);
        entry["wall_seconds"] = wall_before + seconds_since(stage_start);
        entry["progress"] = fraction;
        save_state(state);
        if (elapsed - last_print < 1.0 && fraction < 1.0) return;
        last_print = elapsed;
        std::printf("[experiment %5.1f%%, ETA %s] %s %.0f/%.0f: %s\n", 100.0 * overall,
                    rate > 0 ? duration(eta).c_str() : "?", stage.name.c_str(), done, total, status.c_str());
        std::fflush(stdout);
      };
      std::printf("[experiment] stage %s (%.0f of %.0f %s in all)\n", stage.name.c_str(), stage.units, total_units,
                  stage.unit_name.c_str());
      std::fflush(stdout);
      nlohmann::json summary = stage.run(ctx);
      const double wall = wall_before + seconds_since(stage_start);
      nlohmann::json done{{"stage", stage.name},
                          {"wall_seconds", wall},
                          {"sessions", entry["sessions"]},
                          {"library_version", roel::version},
                          {"summary", summary}};
      std::filesystem::create_directories(ctx.final_directory());
      io::write_file_atomically(ctx.final_directory() / "stage.json", done.dump(1) + "\n");
      entry["state"] = "done";
      entry["wall_seconds"] = wall;
      entry["progress"] = 1.0;
      save_state(state);
      units_before += stage.units;
      std::printf("[experiment] stage %s done (%s of wall time over %d session(s)); outputs in %s\n",
                  stage.name.c_str(), duration(wall).c_str(), entry["sessions"].get<int>(),
                  ctx.final_directory().c_str());
      std::fflush(stdout);
    }
  }

  static std::string duration(double seconds) {
    const long s = std::lround(std::max(0.0, seconds));
    char text[32];
    if (s >= 3600)
      std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
    else
      std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
    return text;
  }

 private:
  nlohmann::json load_state() const {
    if (!std::filesystem::exists(state_path()))
      return {{"format", "roel.pipeline"}, {"config", config_}, {"stages", nlohmann::json::object()}};
    nlohmann::json state;
    try {
      state = parse_json(io::read_file(state_path()), state_path().string());
    } catch (const nlohmann::json::exception& e) {
      throw Error(state_path().string() + ": not valid JSON: " + e.what());
    }
    if (const auto format = state.find("format"); format == state.end() || *format != "roel.pipeline")
      throw Error::invalid(state_path().string(), "format",
                           format == state.end() ? std::string("(missing)") : format->dump(), "\"roel.pipeline\"");
    if (state["config"] != config_)
      throw Error(state_path().string() + ": this directory holds an experiment with other settings (" +
                  state["config"].dump().substr(0, 200) +
                  "...); continue it with the same settings or choose another directory");
    if (!state["stages"].is_object()) state["stages"] = nlohmann::json::object();
    return state;
  }
  void save_state(const nlohmann::json& state) const {
    io::write_file_atomically(state_path(), dump_json(state, state_path().string(), 1) + "\n");
  }

  static double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }

  std::filesystem::path root_;
  nlohmann::json config_;
  std::vector<Stage> stages_;
};

}  // namespace roel::run
