#pragma once
// Reading trained runs back: `roel train` (ROEL) and `roel dads` (DADS, DADS-DR) directories
// hold their learner settings in config.json and their agents in checkpoints; eval, render and
// select load an agent from either kind.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <roel/dads/learner.hpp>
#include <roel/envs/bipedal_walker.hpp>
#include <roel/io/sha256sums.hpp>
#include <roel/poet/run_directory.hpp>

#include "settings.hpp"

namespace roel::cli {

using WalkerAgent = dads::DadsLearner<BipedalWalker>;

/// The file of an exported agent's evaluation weights (DadsLearner::save_evaluation, prefix "agent").
inline constexpr const char* evaluation_weights_file = "evaluation.safetensors";

struct TrainedRun {
  std::filesystem::path dir;
  std::string label;  ///< "ROEL", "DADS" or "DADS-DR"
  nlohmann::json config;
  DadsSettings dads;
  std::uint64_t seed = 0;
};

inline TrainedRun open_run(const std::filesystem::path& dir) {
  RunDirectory run(dir);
  if (!std::filesystem::exists(run.config_path()))
    throw Error(dir.string() + ": not a run directory (no config.json); train one with `roel train` or `roel dads`");
  // A shipped entry (models/<stage>, listed in models/SHA256SUMS) is verified before it loads.
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(dir);
  if (const auto sums = canonical.parent_path() / "SHA256SUMS"; std::filesystem::exists(sums))
    io::verify_sha256sums(sums, canonical.filename().string());
  TrainedRun r;
  r.dir = dir;
  r.config = run.read_config();
  const std::string where = run.config_path().string();
  const std::string command = r.config.value("command", std::string());
  if (command == "train") {
    if (r.config.value("learner", std::string()) != "dads")
      throw Error::invalid(where, "learner", r.config.value("learner", std::string()),
                           "'dads' (skills come from a ROEL run, not from original POET's ES agents)");
    r.label = "ROEL";
    r.seed = r.config.at("poet").value("seed", std::uint64_t{0});
  } else if (command == "dads") {
    r.label = r.config.value("domain_randomization", nlohmann::json()).is_null() ? "DADS" : "DADS-DR";
    r.seed = r.config.contains("run") ? r.config.at("run").value("seed", std::uint64_t{0})
                                      : r.config.value("seed", std::uint64_t{0});
  } else {
    throw Error::invalid(where, "command", command, "'train' or 'dads' (a run made by the roel command)");
  }
  if (!r.config.contains("dads")) throw Error(where + ": no 'dads' learner settings");
  r.dads = DadsSettings::from_json(r.config.at("dads"), where);
  return r;
}

/// The agent of pair `id` in a ROEL run's checkpoint.
inline WalkerAgent load_pair_agent(const TrainedRun& run, const RunDirectory::Checkpoint& checkpoint, std::uint64_t id) {
  WalkerAgent agent = run.dads.make_learner<BipedalWalker>(run.seed);
  agent.load(checkpoint.agents, "pair" + std::to_string(id));
  return agent;
}

/// The agent of a run. ROEL: the active pair `pair` (an id), or by default the oldest active
/// pair — the lineage trained from the run's start. DADS runs have one agent.
inline WalkerAgent load_agent(const TrainedRun& run, std::optional<std::uint64_t> pair = std::nullopt,
                              std::uint64_t* chosen_pair = nullptr) {
  // A run's exported evaluation weights (an experiment stage's final/, models/): one agent.
  if (const auto weights = run.dir / evaluation_weights_file; std::filesystem::exists(weights)) {
    WalkerAgent agent = run.dads.make_learner<BipedalWalker>(run.seed);
    agent.load_evaluation(io::load_safetensors(weights), "agent");
    const auto evaluated = run.config.value("evaluated_pair", nlohmann::json());
    if (pair && (!evaluated.is_number_unsigned() || evaluated.get<std::uint64_t>() != *pair))
      throw Error::invalid(run.dir.string(), "pair", *pair,
                           "the exported agent's pair " + evaluated.dump() + " (evaluation weights hold one agent)");
    if (chosen_pair && evaluated.is_number_unsigned()) *chosen_pair = evaluated.get<std::uint64_t>();
    return agent;
  }
  RunDirectory dir(run.dir);
  const auto checkpoint = dir.read_latest_checkpoint();
  if (!checkpoint) throw Error(run.dir.string() + ": no checkpoint yet (train longer)");
  if (run.label != "ROEL") {
    WalkerAgent agent = run.dads.make_learner<BipedalWalker>(run.seed);
    agent.load(checkpoint->agents, "agent");
    return agent;
  }
  std::vector<std::uint64_t> ids;
  for (const auto& p : checkpoint->state.at("active")) ids.push_back(p.at("id").get<std::uint64_t>());
  std::sort(ids.begin(), ids.end());
  std::uint64_t id = ids.front();
  if (pair) {
    if (std::find(ids.begin(), ids.end(), *pair) == ids.end()) {
      std::string list;
      for (auto i : ids) list += (list.empty() ? "" : ", ") + std::to_string(i);
      throw Error::invalid(run.dir.string(), "pair", *pair, "an active pair id of the latest checkpoint: " + list);
    }
    id = *pair;
  }
  if (chosen_pair) *chosen_pair = id;
  return load_pair_agent(run, *checkpoint, id);
}

/// Every encoding a ROEL run's pairs held (from metrics.jsonl), without repeats.
inline std::vector<TerrainEncoding> visited_encodings(const std::filesystem::path& dir) {
  std::vector<TerrainEncoding> out;
  for (const auto& line : RunDirectory(dir).read_metrics())
    for (const auto& p : line.value("pairs", nlohmann::json::array())) {
      const auto e = TerrainEncoding::from_json_object(p.at("encoding"));
      if (std::find(out.begin(), out.end(), e) == out.end()) out.push_back(e);
    }
  if (out.empty()) throw Error(dir.string() + "/metrics.jsonl: no pairs logged yet (is it a ROEL run?)");
  return out;
}

/// An encoding named on the command line: a preset ("flat", "normal", "hardcore",
/// "out_of_sample") or a JSON object of TerrainEncoding fields.
inline TerrainEncoding parse_encoding(const std::string& text, const std::string& option) {
  if (text == "flat") return TerrainEncoding::flat();
  if (text == "normal") return TerrainEncoding::normal();
  if (text == "hardcore") return TerrainEncoding::hardcore();
  if (text == "out_of_sample") return TerrainEncoding::out_of_sample_test();
  if (text.empty() || text.front() != '{')
    throw Error::invalid(option, "encoding", text, "flat, normal, hardcore, out_of_sample or a JSON object");
  try {
    return TerrainEncoding::from_json(text);
  } catch (const Error& e) {
    throw Error(option + ": " + e.what());
  }
}

}  // namespace roel::cli
