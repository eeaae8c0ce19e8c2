#pragma once
// Reading trained runs back for the command's readers (eval, render, select, sac, plan, Python):
// the library's run/trained_run.hpp with the command's labels, and the command's ways of naming
// terrains (presets, a ROEL run's visited encodings).
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <roel/dads/learner.hpp>
#include <roel/envs/bipedal_walker.hpp>
#include <roel/io/run_directory.hpp>
#include <roel/run/trained_run.hpp>

#include "settings.hpp"

namespace roel::cli {

using WalkerAgent = dads::DadsLearner<envs::BipedalWalker>;
using run::evaluation_weights_file;

/// A run the command made (`roel train`: ROEL; `roel dads`: DADS, DADS-DR), or one made through
/// the library with its DadsSettings stored under "dads": the library's reader
/// (run/trained_run.hpp) plus the label the command prints and the learner's settings.
struct TrainedRun : run::TrainedRun {
  std::string label;  ///< "ROEL", "DADS" or "DADS-DR"
  DadsSettings dads;
};

inline TrainedRun open_run(const std::filesystem::path& dir) {
  TrainedRun r;
  try {
    static_cast<run::TrainedRun&>(r) = run::open_trained_run(dir);
  } catch (const Error& e) {
    if (!std::filesystem::exists(dir / "config.json"))
      throw Error(std::string(e.what()) + "; train one with `roel train` or `roel dads`");
    throw;
  }
  const std::string where = r.where();
  if (r.kind == run::RunKind::poet) {
    // Skills come from a DADS learner: original POET's ES agents have none.
    if (const auto learner = r.config.value("learner", std::string("dads")); learner != "dads")
      throw Error::invalid(where, "learner", learner,
                           "'dads' (skills come from a ROEL run, not from original POET's ES agents)");
    r.label = "ROEL";
  } else {
    r.label = r.config.value("domain_randomization", nlohmann::json()).is_null() ? "DADS" : "DADS-DR";
  }
  r.dads = DadsSettings::of_run_config(r.config, where);
  return r;
}

/// A fresh agent of the run's settings, for the library's loaders to fill in.
inline WalkerAgent fresh_agent(const TrainedRun& run) {
  return run.dads.make_learner<envs::BipedalWalker>(run.seed, run.where());
}

/// The agent of a run: ROEL, the active pair `pair` (an id), or by default the oldest active pair
/// (the lineage trained from the run's start); DADS runs and exported runs have one agent.
inline WalkerAgent load_agent(const TrainedRun& run, std::optional<std::uint64_t> pair = std::nullopt,
                              std::uint64_t* chosen_pair = nullptr) {
  return run::load_agent(run, fresh_agent(run), pair, chosen_pair);
}

/// The agent of pair `id` in a ROEL run's checkpoint.
inline WalkerAgent load_pair_agent(const TrainedRun& run, const io::RunDirectory::Checkpoint& checkpoint,
                                   std::uint64_t id) {
  return run::load_pair(checkpoint, id, fresh_agent(run));
}

/// Every encoding a ROEL run's pairs held (from metrics.jsonl), without repeats.
inline std::vector<envs::TerrainEncoding> visited_encodings(const std::filesystem::path& dir) {
  std::vector<envs::TerrainEncoding> out;
  for (const auto& line : io::RunDirectory(dir).read_metrics())
    for (const auto& p : line.value("pairs", nlohmann::json::array())) {
      const auto e = envs::TerrainEncoding::from_json_object(p.at("encoding"));
      if (std::find(out.begin(), out.end(), e) == out.end()) out.push_back(e);
    }
  if (out.empty()) throw Error(dir.string() + "/metrics.jsonl: no pairs logged yet (is it a ROEL run?)");
  return out;
}

/// An encoding named on the command line: a preset ("flat", "normal", "hardcore",
/// "out_of_sample") or a JSON object of TerrainEncoding fields.
inline envs::TerrainEncoding parse_encoding(const std::string& text, const std::string& option) {
  if (text == "flat") return envs::TerrainEncoding::flat();
  if (text == "normal") return envs::TerrainEncoding::normal();
  if (text == "hardcore") return envs::TerrainEncoding::hardcore();
  if (text == "out_of_sample") return envs::TerrainEncoding::out_of_sample_test();
  if (text.empty() || text.front() != '{')
    throw Error::invalid(option, "encoding", text, "flat, normal, hardcore, out_of_sample or a JSON object");
  try {
    return envs::TerrainEncoding::from_json(text);
  } catch (const Error& e) {
    throw Error(option + ": " + e.what());
  }
}

}  // namespace roel::cli
