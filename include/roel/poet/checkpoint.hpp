#pragma once
/// The schema of a POET checkpoint's contents (the files and their verification are
/// io/run_directory.hpp's): state.json holds the loop's counters and every pair's bookkeeping,
///   {"iteration", "next_id", "annecs", "active": [pair], "archive": [pair]},
///   pair = {"id", "encoding", "terrain_seed", "created_iteration", "recent_scores",
///           "passed_minimal_criterion", "solved"},
/// and agents.safetensors every pair's agent under the prefix "pair<id>". Written and read here
/// only, so the two cannot drift apart.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/io/run_directory.hpp"
#include "roel/io/safetensors.hpp"
#include "roel/poet/ea_pair.hpp"

namespace roel::poet {

/// What a checkpoint restores of the loop.
template <class Encoding, class Agent>
struct PoetState {
  int iteration = 0;  ///< the next iteration to run
  std::uint64_t next_id = 0;
  int annecs = 0;
  std::vector<EaPair<Encoding, Agent>> active, archive;
};

/// Where a pair's agent lives in agents.safetensors.
inline std::string agent_prefix(std::uint64_t pair_id) { return "pair" + std::to_string(pair_id); }

/// A pair's bookkeeping as state.json stores it (the agent goes to safetensors).
template <class Encoding, class Agent>
nlohmann::json pair_state_json(const EaPair<Encoding, Agent>& p) {
  return {{"id", p.id},
          {"encoding", nlohmann::json::parse(p.encoding.to_json())},
          {"terrain_seed", p.terrain_seed},
          {"created_iteration", p.created_iteration},
          {"recent_scores", std::vector<double>(p.recent_scores.begin(), p.recent_scores.end())},
          {"passed_minimal_criterion", p.passed_minimal_criterion},
          {"solved", p.solved}};
}

/// state.json and agents.safetensors of the loop's state.
template <class Encoding, class Agent>
std::pair<nlohmann::json, io::TensorFile> checkpoint_contents(int iteration, std::uint64_t next_id, int annecs,
                                                              const std::vector<EaPair<Encoding, Agent>>& active,
                                                              const std::vector<EaPair<Encoding, Agent>>& archive) {
  nlohmann::json state{{"iteration", iteration}, {"next_id", next_id}, {"annecs", annecs}};
  state["active"] = nlohmann::json::array();
  state["archive"] = nlohmann::json::array();
  io::TensorFile agents;
  for (const auto* list : {&active, &archive})
    for (const auto& p : *list) {
      state[list == &active ? "active" : "archive"].push_back(pair_state_json(p));
      p.agent.save(agents, agent_prefix(p.id));
    }
  return {std::move(state), std::move(agents)};
}

/// The loop's state from a verified checkpoint, agents loaded into copies of `template_agent`.
/// Throws roel::Error naming the file on a malformed state or an agent that does not load.
template <class Encoding, class Agent>
PoetState<Encoding, Agent> read_poet_state(const io::RunDirectory::Checkpoint& checkpoint,
                                           const Agent& template_agent) {
  const std::string where = (checkpoint.directory / "state.json").string();
  PoetState<Encoding, Agent> out;
  try {
    const auto& s = checkpoint.state;
    out.iteration = s.at("iteration").get<int>();
    out.next_id = s.at("next_id").get<std::uint64_t>();
    out.annecs = s.at("annecs").get<int>();
    auto read_pairs = [&](const nlohmann::json& list) {
      std::vector<EaPair<Encoding, Agent>> pairs;
      for (const auto& j : list) {
        EaPair<Encoding, Agent> p(j.at("id").get<std::uint64_t>(), Encoding::from_json(j.at("encoding").dump()),
                                  j.at("terrain_seed").get<std::uint64_t>(), template_agent,
                                  j.at("created_iteration").get<int>());
        for (double v : j.at("recent_scores")) p.recent_scores.push_back(v);
        p.passed_minimal_criterion = j.at("passed_minimal_criterion").get<bool>();
        p.solved = j.at("solved").get<bool>();
        p.agent.load(checkpoint.agents, agent_prefix(p.id));
        pairs.push_back(std::move(p));
      }
      return pairs;
    };
    out.active = read_pairs(s.at("active"));
    out.archive = read_pairs(s.at("archive"));
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": malformed checkpoint state: " + e.what());
  } catch (const Error& e) {
    throw Error(checkpoint.directory.string() + ": " + e.what());
  }
  if (out.active.empty()) throw Error(where + ": checkpoint has no active pairs");
  return out;
}

}  // namespace roel::poet
