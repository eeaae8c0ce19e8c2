#pragma once
/// The schema of a POET run's metrics.jsonl: one JSON object per iteration, written by the loop
/// (poet/loop.hpp) from the decisions of its rules (reproduction.hpp, transfer.hpp, annecs.hpp)
/// and read back by `roel summary`, `roel report` and the Python module. Records name pairs by
/// id; the rules decide by index, the loop translates.
///
/// A line: {"iteration", "reproduction"? (reproduction steps), "transfers"? (transfer steps with
/// more than one pair), "numerical_faults"? (when any), "pairs": [{"id", "name", "encoding",
/// "score", "recent_best"}], "archive": [ids], "annecs", "timings_seconds": {"reproduce",
/// "optimize", "transfer", "previous_checkpoint"}}.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "roel/poet/reproduction.hpp"

namespace roel::poet {

/// "mc_lower", "mc_upper", or null for a score that passed.
inline nlohmann::json mc_bound_json(const std::optional<McBound>& bound) {
  if (!bound) return nullptr;
  return *bound == McBound::upper ? "mc_upper" : "mc_lower";
}

/// A child and its parent's agent's score in it (the minimal criterion's test).
struct CandidateRecord {
  std::string name;
  std::uint64_t parent = 0;
  double parent_score = 0.0;
  std::optional<McBound> refused_by;
};

/// A child offered admission: its novelty, its initial agent and score, and the outcome (an id
/// when admitted, the refusing bound when not).
struct AdmissionRecord {
  std::optional<std::uint64_t> id;
  std::string name;
  std::uint64_t parent = 0;
  double novelty = 0.0;
  std::uint64_t source = 0;
  bool fine_tuned = false;
  double score = 0.0;
  std::optional<McBound> refused_by;
};

/// The score matrix behind PATA-EC: rows are environments (population, then candidates),
/// columns the agents named by id.
struct ScoreMatrixRecord {
  std::vector<std::uint64_t> agents;
  Eigen::MatrixXd population_scores, candidate_scores;
};

/// One reproduction step: the eligible parents, every candidate's minimal-criterion test, the
/// admitted and refused children, the pairs retired, and (when logged) the PATA-EC scores.
struct ReproductionRecord {
  std::vector<std::uint64_t> eligible;
  std::vector<CandidateRecord> candidates;
  std::vector<AdmissionRecord> admitted, refused;
  std::vector<std::uint64_t> retired;
  std::optional<ScoreMatrixRecord> pata_ec_scores;
};

/// One adoption of a transfer step.
struct TransferRecord {
  std::uint64_t target = 0, source = 0;
  bool fine_tuned = false;
  double score = 0.0, threshold = 0.0;
};

/// Wall-clock seconds of an iteration's phases, and of writing the previous checkpoint.
struct IterationTimings {
  double reproduce = 0.0, optimize = 0.0, transfer = 0.0, previous_checkpoint = 0.0;
};

inline nlohmann::json to_json(const ScoreMatrixRecord& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (const Eigen::MatrixXd* block : {&m.population_scores, &m.candidate_scores})
    for (Eigen::Index e = 0; e < block->rows(); ++e) {
      std::vector<double> row(static_cast<std::size_t>(block->cols()));
      for (Eigen::Index a = 0; a < block->cols(); ++a) row[static_cast<std::size_t>(a)] = (*block)(e, a);
      rows.push_back(row);
    }
  return {{"agents", m.agents}, {"rows", rows}};
}

inline nlohmann::json to_json(const ReproductionRecord& r) {
  nlohmann::json log{{"eligible", r.eligible},
                     {"candidates", nlohmann::json::array()},
                     {"admitted", nlohmann::json::array()},
                     {"refused", nlohmann::json::array()},
                     {"retired", r.retired}};
  for (const auto& c : r.candidates)
    log["candidates"].push_back({{"name", c.name},
                                 {"parent", c.parent},
                                 {"parent_score", c.parent_score},
                                 {"passed_minimal_criterion", !c.refused_by},
                                 {"refused_by", mc_bound_json(c.refused_by)}});
  for (const auto* list : {&r.admitted, &r.refused})
    for (const auto& a : *list) {
      nlohmann::json entry{{"name", a.name},
                           {"parent", a.parent},
                           {"novelty", a.novelty},
                           {"initial_agent", {{"source", a.source}, {"fine_tuned", a.fine_tuned}}},
                           {"score", a.score}};
      if (a.id) entry["id"] = *a.id;
      if (a.refused_by) entry["refused_by"] = mc_bound_json(a.refused_by);
      log[list == &r.admitted ? "admitted" : "refused"].push_back(entry);
    }
  if (r.pata_ec_scores) log["pata_ec_scores"] = to_json(*r.pata_ec_scores);
  return log;
}

inline nlohmann::json to_json(const std::vector<TransferRecord>& transfers) {
  nlohmann::json log = nlohmann::json::array();
  for (const auto& t : transfers)
    log.push_back({{"target", t.target},
                   {"source", t.source},
                   {"fine_tuned", t.fine_tuned},
                   {"score", t.score},
                   {"threshold", t.threshold}});
  return log;
}

/// A numerical fault an agent detected and rolled back from (core/numerical_fault.hpp), with
/// the pair it happened in.
template <class Fault>
nlohmann::json fault_json(const Fault& fault, std::uint64_t pair) {
  nlohmann::json j = fault.to_json();
  j["pair"] = pair;
  return j;
}

/// The metrics line of one iteration. `numerical_faults` is an array (from fault_json), left
/// out when empty.
template <class Pair>
nlohmann::json iteration_metrics(int iteration, const std::optional<ReproductionRecord>& reproduction,
                                 const std::optional<std::vector<TransferRecord>>& transfers,
                                 const nlohmann::json& numerical_faults, const std::vector<Pair>& active,
                                 const std::vector<Pair>& archive, int annecs, const IterationTimings& timings) {
  nlohmann::json line{{"iteration", iteration}};
  if (reproduction) line["reproduction"] = to_json(*reproduction);
  if (transfers) line["transfers"] = to_json(*transfers);
  if (!numerical_faults.empty()) line["numerical_faults"] = numerical_faults;
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : active)
    pairs.push_back({{"id", p.id},
                     {"name", p.encoding.name()},
                     {"encoding", nlohmann::json::parse(p.encoding.to_json())},
                     {"score", p.score()},
                     {"recent_best", p.recent_best()}});
  line["pairs"] = pairs;
  nlohmann::json archived = nlohmann::json::array();
  for (const auto& p : archive) archived.push_back(p.id);
  line["archive"] = archived;
  line["annecs"] = annecs;
  line["timings_seconds"] = {{"reproduce", timings.reproduce},
                             {"optimize", timings.optimize},
                             {"transfer", timings.transfer},
                             {"previous_checkpoint", timings.previous_checkpoint}};
  return line;
}

/// Whether `line` has the shape of an iteration's metrics line as far as its readers rely on it
/// (`roel summary`, `roel report`): an object with an "iteration" count; "annecs" a count;
/// "pairs" a list of {"id": count, "name": text, "encoding"}; "archive" a list of ids; a
/// "reproduction" object's lists lists, its candidates and refusals objects, its admissions
/// {"id", "name", "parent"}. Keys a reader defaults may be absent. The check sits beside
/// `iteration_metrics` so that the shape has one place: a line that parses but fails it is
/// damage, skipped as `RunDirectory::read_metrics` skips a line that does not parse.
inline bool is_iteration_metrics(const nlohmann::json& line) {
  const auto count = [](const nlohmann::json& v) {
    return v.is_number_unsigned() && v.get<std::uint64_t>() <= std::uint64_t(std::numeric_limits<int>::max());
  };
  const auto id = [](const nlohmann::json& v) { return v.is_number_unsigned(); };
  const auto list_of = [](const nlohmann::json& object, const char* key, auto&& element) {
    const auto it = object.find(key);
    if (it == object.end()) return true;
    if (!it->is_array()) return false;
    for (const auto& e : *it)
      if (!element(e)) return false;
    return true;
  };
  const auto named = [&](const nlohmann::json& e, const char* third) {
    return e.is_object() && e.contains("id") && id(e["id"]) && e.contains("name") && e["name"].is_string() &&
           e.contains(third);
  };
  const auto pair = [&](const nlohmann::json& p) { return named(p, "encoding"); };
  const auto admitted = [&](const nlohmann::json& a) { return named(a, "parent"); };
  const auto object = [](const nlohmann::json& c) { return c.is_object(); };
  const auto any = [](const nlohmann::json&) { return true; };
  if (!line.is_object() || !line.contains("iteration") || !count(line["iteration"])) return false;
  if (line.contains("annecs") && !count(line["annecs"])) return false;
  if (!list_of(line, "pairs", pair) || !list_of(line, "archive", id)) return false;
  const auto repro = line.find("reproduction");
  if (repro == line.end() || !repro->is_object()) return true;  // readers read an object only
  return list_of(*repro, "candidates", object) && list_of(*repro, "refused", object) &&
         list_of(*repro, "admitted", admitted) && list_of(*repro, "retired", any);
}

}  // namespace roel::poet
