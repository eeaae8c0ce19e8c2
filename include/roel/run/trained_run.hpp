#pragma once
/// Reading a trained run back: the one way every reader (evaluation, rendering, selection,
/// fine-tuning, Python) opens a run directory and loads an agent from it.
///
/// A run directory is one of
/// - a POET run (`POET::run`: config.json holds "poet"), whose agents are its pairs';
/// - a single-learner run (`run::LearnerRun`: config.json holds "run"), with one agent;
/// - either, exported: config.json and the evaluation weights of one agent
///   (`evaluation.safetensors`, what an agent's `save_evaluation(file, "agent")` writes), as an
///   experiment stage's final/ or a shipped models/ entry. A shipped entry (its parent folder
///   holds SHA256SUMS) is verified before anything loads.
/// What the agent is (which learner, its settings) is the program's to say: `load_agent` takes a
/// freshly made agent of the run's settings and fills in its trained weights; for DADS agents:
///   const auto run = run::open_trained_run(dir);
///   auto agent = run::load_agent(run, dads::DadsSettings::of_run_config(run.config, run.where())
///                                         .make_learner<BipedalWalker>(run.seed));
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/io/run_directory.hpp"
#include "roel/io/safetensors.hpp"
#include "roel/io/sha256sums.hpp"
#include "roel/poet/checkpoint.hpp"

namespace roel::run {

/// The file of an exported agent's evaluation weights (prefix "agent").
inline constexpr const char* evaluation_weights_file = "evaluation.safetensors";

enum class RunKind { poet, learner };

struct TrainedRun {
  std::filesystem::path dir;
  nlohmann::json config;  ///< config.json as stored
  RunKind kind = RunKind::poet;
  std::uint64_t seed = 0;  ///< the run's master seed (its agents' initialization stream)
  bool exported = false;   ///< holds evaluation weights of one agent, no checkpoints
  /// An exported POET run: the pair whose agent it holds ("evaluated_pair"), when recorded.
  std::optional<std::uint64_t> exported_pair;

  std::string where() const { return (dir / "config.json").string(); }
};

/// Opens the run in `dir`; an Error names the directory and what it lacks.
inline TrainedRun open_trained_run(const std::filesystem::path& dir) {
  io::RunDirectory directory(dir);
  if (!std::filesystem::exists(directory.config_path()))
    throw Error(dir.string() + ": not a run directory (no config.json)");
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(dir);
  if (const auto sums = canonical.parent_path() / "SHA256SUMS"; std::filesystem::exists(sums))
    io::verify_sha256sums(sums, canonical.filename().string(), {"config.json", evaluation_weights_file});
  TrainedRun r;
  r.dir = dir;
  r.config = directory.read_config();
  const std::string where = r.where();
  if (!r.config.is_object()) throw Error(where + ": expected a JSON object");
  try {
    if (r.config.contains("poet")) {
      r.kind = RunKind::poet;
      r.seed = r.config.at("poet").value("seed", std::uint64_t{0});
    } else if (r.config.contains("run")) {
      r.kind = RunKind::learner;
      r.seed = r.config.at("run").value("seed", std::uint64_t{0});
    } else if (r.config.contains("seed")) {  // single-learner runs made before LearnerRun
      r.kind = RunKind::learner;
      r.seed = r.config.at("seed").get<std::uint64_t>();
    } else {
      throw Error::invalid(where, "poet/run", "(neither)",
                           "a POET run's 'poet' or a single-learner run's 'run' settings");
    }
    if (const auto p = r.config.find("evaluated_pair"); p != r.config.end() && p->is_number_unsigned())
      r.exported_pair = p->get<std::uint64_t>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": malformed seed: " + e.what());
  }
  r.exported = std::filesystem::exists(dir / evaluation_weights_file);
  return r;
}

/// The ids of the active pairs of a POET run's checkpoint, ascending.
inline std::vector<std::uint64_t> active_pairs(const io::RunDirectory::Checkpoint& checkpoint) {
  std::vector<std::uint64_t> ids;
  try {
    for (const auto& p : checkpoint.state.at("active")) ids.push_back(p.at("id").get<std::uint64_t>());
  } catch (const nlohmann::json::exception& e) {
    throw Error((checkpoint.directory / "state.json").string() + ": malformed 'active' pairs: " + e.what());
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

/// The agent of pair `id` in a POET run's checkpoint, loaded into `agent` (freshly made with the
/// run's settings).
template <class Agent>
Agent load_pair(const io::RunDirectory::Checkpoint& checkpoint, std::uint64_t id, Agent agent) {
  agent.load(checkpoint.agents, poet::agent_prefix(id));
  return agent;
}

/// The trained agent of `run`, loaded into `agent` (freshly made with the run's settings).
/// POET runs: the active pair `pair` of the latest checkpoint, by default the oldest — the
/// lineage trained from the run's start; `chosen_pair` receives the pair used. An exported run
/// holds one agent: a `pair` other than its own is refused.
template <class Agent>
Agent load_agent(const TrainedRun& run, Agent agent, std::optional<std::uint64_t> pair = std::nullopt,
                 std::uint64_t* chosen_pair = nullptr) {
  if (run.exported) {
    if constexpr (requires(Agent & a, const io::TensorFile& f) { a.load_evaluation(f, "agent"); }) {
      agent.load_evaluation(io::load_safetensors(run.dir / evaluation_weights_file), "agent");
    } else {
      throw Error(run.dir.string() + ": holds exported evaluation weights, which this agent type cannot load");
    }
    if (pair && run.exported_pair != pair)
      throw Error::invalid(
          run.dir.string(), "pair", *pair,
          "the exported agent's pair " +
              (run.exported_pair ? std::to_string(*run.exported_pair) : std::string("(none recorded)")) +
              " (evaluation weights hold one agent)");
    if (chosen_pair && run.exported_pair) *chosen_pair = *run.exported_pair;
    return agent;
  }
  const auto checkpoint = io::RunDirectory(run.dir).read_latest_checkpoint();
  if (!checkpoint) throw Error(run.dir.string() + ": no checkpoint yet (train longer)");
  if (run.kind == RunKind::learner) {
    if (pair) throw Error::invalid(run.dir.string(), "pair", *pair, "no pair: a single-learner run has one agent");
    agent.load(checkpoint->agents, "agent");
    return agent;
  }
  const std::vector<std::uint64_t> ids = active_pairs(*checkpoint);
  if (ids.empty()) throw Error((checkpoint->directory / "state.json").string() + ": no active pair");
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
  return load_pair(*checkpoint, id, std::move(agent));
}

}  // namespace roel::run
