#pragma once
// A POET run's history from its metrics.jsonl lines: per iteration the population, ANNECS and
// what reproduction did, and the tree of environments (every pair, its parent, the iteration
// that admitted it, whether it is archived now). `roel summary` tabulates it; `roel report`
// draws it.
#include <cstdint>
#include <map>
#include <vector>

#include <nlohmann/json.hpp>

#include <roel/poet/metrics.hpp>

namespace roel::cli {

/// The POET iterations' lines of `lines`. read_metrics skips a line that does not parse (a
/// damaged block); a line that parses but is not a POET iteration's (a damaged block that still
/// parses, `7`, or a hand edit) is damage too, skipped alike: it costs that line, not the history.
inline std::vector<nlohmann::json> poet_lines(const std::vector<nlohmann::json>& lines) {
  std::vector<nlohmann::json> kept;
  for (const auto& line : lines)
    if (poet::is_iteration_metrics(line)) kept.push_back(line);
  return kept;
}

/// {"iterations": [...], "tree": [...]} from the metrics lines in order (a run still going:
/// the lines so far), the POET iterations' lines only (`poet_lines`).
inline nlohmann::json poet_history(const std::vector<nlohmann::json>& all_lines) {
  const std::vector<nlohmann::json> lines = poet_lines(all_lines);
  nlohmann::json iterations = nlohmann::json::array();
  nlohmann::json nodes = nlohmann::json::array();
  std::map<std::uint64_t, bool> archived;
  if (!lines.empty())
    for (const auto& p : lines.front().value("pairs", nlohmann::json::array()))
      nodes.push_back({{"id", p.at("id")}, {"name", p.at("name")}, {"parent", nullptr}, {"created", 0}});
  for (const auto& line : lines) {
    nlohmann::json it{{"iteration", line.at("iteration")},
                      {"annecs", line.value("annecs", 0)},
                      {"active", line.value("pairs", nlohmann::json::array()).size()},
                      {"archived", line.value("archive", nlohmann::json::array()).size()}};
    const auto repro = line.value("reproduction", nlohmann::json());
    if (repro.is_object()) {
      // Refusals by either check: the parent's agent (candidates), the best initial agent (refused).
      int lower = 0, upper = 0;
      for (const char* list : {"candidates", "refused"})
        for (const auto& c : repro.value(list, nlohmann::json::array())) {
          const auto by = c.value("refused_by", nlohmann::json());
          lower += by == "mc_lower";
          upper += by == "mc_upper";
        }
      it["candidates"] = repro.value("candidates", nlohmann::json::array()).size();
      it["admitted"] = repro.value("admitted", nlohmann::json::array()).size();
      it["refused_mc_lower"] = lower;
      it["refused_mc_upper"] = upper;
      it["retired"] = repro.value("retired", nlohmann::json::array());
      for (const auto& a : repro.value("admitted", nlohmann::json::array()))
        nodes.push_back({{"id", a.at("id")},
                         {"name", a.at("name")},
                         {"parent", a.at("parent")},
                         {"created", line.at("iteration")},
                         {"initial_agent", a.value("initial_agent", nlohmann::json())}});
    }
    if (line.contains("transfers")) it["transfers"] = line.at("transfers").size();
    iterations.push_back(it);
  }
  if (!lines.empty())
    for (const auto& id : lines.back().value("archive", nlohmann::json::array()))
      archived[id.get<std::uint64_t>()] = true;
  for (auto& n : nodes) n["archived"] = archived.count(n.at("id").get<std::uint64_t>()) > 0;
  return {{"iterations", iterations}, {"tree", nodes}};
}

}  // namespace roel::cli
