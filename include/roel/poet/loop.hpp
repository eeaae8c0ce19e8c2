#pragma once
/// POET<Env, Learner, Novelty, Executor> — the generic Paired Open-Ended Trailblazer loop
/// (Wang et al. 2019, 2020), as ROEL uses it (paper §3.1, appendix A.2).
///
/// Each iteration:
///   1. reproduce (every `reproduce_every` iterations, iteration > 0): eligible parents mutate,
///      children pass the minimal criterion, the most novel are admitted with the best
///      transferred agent, the oldest pairs retire to the archive over capacity;
///   2. optimize: every active pair takes `training_steps_per_iteration` training steps, then
///      scores itself (in parallel across pairs);
///   3. transfer (every `transfer_every` iterations): agents move to where they do better;
///   4. log one metrics line and write a checkpoint.
///
/// @tparam Env      an EvolvableEnvironment (BipedalWalker, PointMass, or the user's own)
/// @tparam Agent    a Learner<Env> (DadsLearner for ROEL, EsLearner for original POET)
/// @tparam Novelty  PataEc (ROEL) or EncodingDistance (original POET)
/// @tparam Exec     SerialExecutor, ThreadExecutor, MpiExecutor, ... (runs the independent jobs,
///                  given as data: PoetJob, see poet/jobs.hpp)
///
/// Determinism: every job draws from its own stream Rng::stream(seed, {iteration, ids...},
/// purpose), and decisions are made from complete job results in a fixed order, so the run is
/// the same with any executor and any number of workers, and resume continues exactly.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/progress.hpp"
#include "roel/core/rng.hpp"
#include "roel/exec/threads.hpp"
#include "roel/io/directory_lock.hpp"
#include "roel/poet/config.hpp"
#include "roel/poet/ea_pair.hpp"
#include "roel/poet/jobs.hpp"
#include "roel/poet/novelty.hpp"
#include "roel/poet/run_directory.hpp"

namespace roel {

/// The minimal criterion (Brant & Stanley 2017): an environment is neither too hard nor too
/// easy for an agent when its score lies in [lower, upper].
inline bool minimal_criterion(double score, double lower, double upper) {
  return score >= lower && score <= upper;
}

template <EvolvableEnvironment Env, class Agent, class Novelty = PataEc, class Exec = ThreadExecutor>
  requires Learner<Agent, Env> && Executor<Exec>
class POET {
 public:
  using Encoding = typename Env::Encoding;
  using Pair = EaPair<Encoding, Agent>;

  /// A new run from one pair: `initial_encoding` (ROEL: the all-zero encoding) with
  /// `initial_agent`. The agent is also the template that checkpoints load into.
  POET(PoetConfig config, Encoding initial_encoding, Agent initial_agent, Exec& executor)
      : config_(std::move(config)), template_agent_(initial_agent), executor_(executor) {
    config_.validate();
    Pair first(next_id_++, std::move(initial_encoding), Rng::stream(config_.seed, {0}, Purpose::terrain).next(),
               std::move(initial_agent), 0);
    active_.push_back(std::move(first));
  }

  const PoetConfig& config() const noexcept { return config_; }
  const std::vector<Pair>& active() const noexcept { return active_; }
  const std::vector<Pair>& archive() const noexcept { return archive_; }
  /// The next iteration to run (= iterations completed).
  int iteration() const noexcept { return iteration_; }
  /// Accumulated number of novel environments created and solved: admitted through the MC,
  /// and later scored at or above the reproduction threshold by their own agent.
  int annecs() const noexcept { return annecs_; }

  /// How a parent's encoding mutates: `f(parent, rng)` in place of `Encoding::mutate(rng)`,
  /// e.g. with bounds (TerrainMutation). Not stored in the run: a program that sets it
  /// stores its settings with the run's config and sets it again on resume.
  using Mutation = std::function<Encoding(const Encoding&, Rng&)>;
  void set_mutation(Mutation mutation) { mutation_ = std::move(mutation); }

  /// Runs iterations until `config.iterations`, logging and checkpointing into `run_dir`
  /// when given. A new run refuses a directory that already holds one (use resume).
  /// `extra_config` (an object) is stored in the new run's config.json beside the POET
  /// settings: what a program needs to rebuild its agents from the run (e.g. learner settings).
  /// `on_iteration(line)` runs after each iteration's checkpoint (e.g. a pipeline's progress);
  /// without it a progress bar is printed.
  void run(const std::optional<std::filesystem::path>& run_dir = std::nullopt,
           const nlohmann::json& extra_config = nlohmann::json::object(),
           const std::function<void(const nlohmann::json&)>& on_iteration = {}) {
    // One writer per run directory (resume() took the lock when it opened this one).
    std::optional<io::WritingScope> writing;
    if (run_dir) writing.emplace(writer_lock_, *run_dir);
    std::optional<RunDirectory> dir;
    if (run_dir) {
      dir.emplace(*run_dir);
      if (iteration_ == 0 && !resumed_) {
        nlohmann::json stored = extra_config.is_object() ? extra_config : nlohmann::json::object();
        stored["poet"] = config_.to_json();
        stored["novelty"] = Novelty::name;
        dir->create(stored);
      }
    }
    Progress progress(config_.iterations, iteration_);
    while (iteration_ < config_.iterations) {
      const nlohmann::json line = step();
      if (dir) {
        dir->append_metrics(line);
        const auto t0 = std::chrono::steady_clock::now();
        write_checkpoint(*dir);
        last_checkpoint_seconds_ = seconds_since(t0);
      }
      if (on_iteration) on_iteration(line);
      else progress.update(iteration_, status_text());
    }
  }

  /// "pairs 3 (+1 archived), best score …, ANNECS …".
  std::string status_text() const {
    double best = -std::numeric_limits<double>::infinity();
    for (const auto& p : active_) best = std::max(best, p.score());
    char buffer[128];
    std::snprintf(buffer, sizeof buffer, "pairs %zu (+%zu archived), best score %.3f, ANNECS %d", active_.size(),
                  archive_.size(), best, annecs_);
    return buffer;
  }

  /// Continues the run in `run_dir` from its latest checkpoint. `iterations` > 0 overrides how
  /// far to run (to extend a finished run); everything else comes from the run's config. A run
  /// stopped before its first checkpoint starts over from the default encoding (ROEL's flat
  /// start) with `agent_template` as its initial agent. A checkpoint that fails verification
  /// (checksums, version, config, network shapes) is refused before anything on disk changes.
  static POET resume(const std::filesystem::path& run_dir, Agent agent_template, Exec& executor,
                     int iterations = 0) {
    RunDirectory dir(run_dir);
    if (!std::filesystem::exists(dir.config_path()))
      throw Error(run_dir.string() + ": holds no run to resume (no config.json); start a new run there");
    // Before anything is read to change: a second process must leave the run as it is.
    auto lock = std::make_shared<io::DirectoryLock>(run_dir);
    const nlohmann::json stored = dir.read_config();
    if (!stored.contains("poet")) throw Error(dir.config_path().string() + ": no 'poet' settings");
    PoetConfig config = PoetConfig::from_json(stored.at("poet"), dir.config_path().string());
    if (stored.value("novelty", std::string()) != Novelty::name)
      throw Error::invalid(dir.config_path().string(), "novelty", stored.value("novelty", std::string()),
                           std::string("'") + Novelty::name + "' (the novelty this program runs)");
    const auto checkpoint = dir.read_latest_checkpoint();
    if (iterations > 0) config.iterations = iterations;
    POET poet(config, Encoding{}, agent_template, executor);
    if (checkpoint) poet.load_state(*checkpoint);
    poet.resumed_ = true;
    poet.writer_lock_ = std::move(lock);
    dir.truncate_metrics_after(poet.iteration_ - 1);
    dir.remove_leftovers();  // verified: now a crash's hidden leftovers may go
    return poet;
  }

  /// One iteration; returns its metrics line.
  nlohmann::json step() {
    nlohmann::json line{{"iteration", iteration_}};
    const auto t0 = std::chrono::steady_clock::now();
    if (iteration_ > 0 && iteration_ % config_.reproduce_every == 0) line["reproduction"] = reproduce();
    const auto t1 = std::chrono::steady_clock::now();
    optimize();
    const auto t2 = std::chrono::steady_clock::now();
    if (active_.size() > 1 && iteration_ % config_.transfer_every == 0) line["transfers"] = transfer();
    const auto t3 = std::chrono::steady_clock::now();
    update_annecs();
    // Numerical faults the agents detected and rolled back from (core/numerical_fault.hpp).
    if constexpr (requires(Agent& a) { a.take_numerical_faults(); }) {
      nlohmann::json faults = nlohmann::json::array();
      for (auto& p : active_)
        for (const auto& fault : p.agent.take_numerical_faults()) {
          faults.push_back(fault.to_json());
          faults.back()["pair"] = p.id;
        }
      if (!faults.empty()) line["numerical_faults"] = faults;
    }
    nlohmann::json pairs = nlohmann::json::array();
    for (const auto& p : active_)
      pairs.push_back({{"id", p.id}, {"name", p.encoding.name()},
                       {"encoding", nlohmann::json::parse(p.encoding.to_json())},
                       {"score", p.score()}, {"recent_best", p.recent_best()}});
    line["pairs"] = pairs;
    nlohmann::json archived = nlohmann::json::array();
    for (const auto& p : archive_) archived.push_back(p.id);
    line["archive"] = archived;
    line["annecs"] = annecs_;
    line["timings_seconds"] = {{"reproduce", seconds_between(t0, t1)}, {"optimize", seconds_between(t1, t2)},
                               {"transfer", seconds_between(t2, t3)},
                               {"previous_checkpoint", last_checkpoint_seconds_}};
    ++iteration_;
    return line;
  }

 private:
  // --- 2. Optimize ---------------------------------------------------------------------------
  void optimize() {
    const int iteration = iteration_;
    std::vector<Job> jobs;
    for (Pair& pair : active_)
      jobs.push_back({&pair.agent, &pair.agent, pair.encoding, pair.terrain_seed, config_.training_steps_per_iteration,
                      Rng::stream(config_.seed, {std::uint64_t(iteration), pair.id}, Purpose::training),
                      Rng::stream(config_.seed, {std::uint64_t(iteration), pair.id}, Purpose::evaluation)});
    const auto results = run_poet_jobs(executor_, jobs);
    for (std::size_t i = 0; i < active_.size(); ++i) active_[i].record_score(results[i].score, config_.transfer_window);
  }

  // --- Evaluation cells ----------------------------------------------------------------------
  using Job = PoetJob<Env, Agent>;
  struct Cell {
    const Agent* agent;
    std::uint64_t agent_id;
    const Encoding* encoding;
    std::uint64_t terrain_seed;
    std::uint64_t env_key;  ///< identifies the environment in the rng stream
  };

  /// Scores each (agent, environment) cell in parallel, each from its own stream.
  std::vector<double> evaluate(const std::vector<Cell>& cells, Purpose purpose) {
    const int iteration = iteration_;
    std::vector<Job> jobs;
    jobs.reserve(cells.size());
    for (const Cell& c : cells)
      jobs.push_back({c.agent, nullptr, *c.encoding, c.terrain_seed, 0, Rng{},
                      Rng::stream(config_.seed, {std::uint64_t(iteration), c.env_key, c.agent_id}, purpose)});
    std::vector<double> scores;
    scores.reserve(cells.size());
    for (const auto& r : run_poet_jobs(executor_, jobs)) scores.push_back(r.score);
    return scores;
  }

  /// Agents of the population: active then archived.
  std::vector<const Pair*> population() const {
    std::vector<const Pair*> all;
    for (const auto& p : active_) all.push_back(&p);
    for (const auto& p : archive_) all.push_back(&p);
    return all;
  }

  bool encoding_taken(const Encoding& e, const std::vector<Encoding>& siblings) const {
    for (const auto* p : population())
      if (p->encoding == e) return true;
    return std::find(siblings.begin(), siblings.end(), e) != siblings.end();
  }

  // --- 1. Reproduce --------------------------------------------------------------------------
  struct Candidate {
    Encoding encoding;
    std::uint64_t terrain_seed;
    std::uint64_t parent_id;
    std::size_t parent_index;
    std::uint64_t key;  ///< stream key of the candidate environment
    double parent_score = 0.0;
    double novelty = 0.0;
  };

  nlohmann::json reproduce() {
    nlohmann::json log{{"eligible", nlohmann::json::array()}, {"candidates", nlohmann::json::array()},
                       {"admitted", nlohmann::json::array()}, {"refused", nlohmann::json::array()},
                       {"retired", nlohmann::json::array()}};
    std::vector<std::size_t> eligible;
    for (std::size_t i = 0; i < active_.size(); ++i)
      if (active_[i].score() >= config_.reproduction_threshold) {
        eligible.push_back(i);
        log["eligible"].push_back(active_[i].id);
      }
    if (eligible.empty()) return log;

    // Children: mutate each eligible parent, rejecting encodings already in the population.
    std::vector<Candidate> candidates;
    std::vector<Encoding> taken;
    for (std::size_t parent : eligible) {
      for (int c = 0; c < config_.children_per_parent; ++c) {
        Rng rng = Rng::stream(config_.seed, {std::uint64_t(iteration_), active_[parent].id, std::uint64_t(c)},
                              Purpose::mutation);
        std::optional<Encoding> child;
        for (int attempt = 0; attempt < config_.max_mutation_attempts && !child; ++attempt) {
          Encoding e = mutation_ ? mutation_(active_[parent].encoding, rng) : active_[parent].encoding.mutate(rng);
          if (!encoding_taken(e, taken)) child = std::move(e);
        }
        if (!child) continue;
        taken.push_back(*child);
        const std::uint64_t key = (std::uint64_t(1) << 63) | (std::uint64_t(iteration_) << 32) | candidates.size();
        candidates.push_back({*child, rng.next(), active_[parent].id, parent, key});
      }
    }

    // Minimal criterion with the parent's agent in the child environment.
    std::vector<Cell> cells;
    for (const auto& c : candidates)
      cells.push_back({&active_[c.parent_index].agent, c.parent_id, &c.encoding, c.terrain_seed, c.key});
    const auto parent_scores = evaluate(cells, Purpose::minimal_criterion);
    std::vector<Candidate> passing;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      candidates[i].parent_score = parent_scores[i];
      const bool pass = minimal_criterion(parent_scores[i], config_.mc_lower, config_.mc_upper);
      log["candidates"].push_back({{"name", candidates[i].encoding.name()}, {"parent", candidates[i].parent_id},
                                   {"parent_score", parent_scores[i]}, {"passed_minimal_criterion", pass},
                                   {"refused_by", refused_by(parent_scores[i])}});
      if (pass) passing.push_back(candidates[i]);
    }
    if (passing.empty()) return log;

    // Novelty, most novel first (stable: ties keep candidate order).
    const auto novelty = compute_novelty(passing, log);
    for (std::size_t i = 0; i < passing.size(); ++i) passing[i].novelty = novelty[i];
    std::stable_sort(passing.begin(), passing.end(),
                     [](const Candidate& a, const Candidate& b) { return a.novelty > b.novelty; });

    int admitted = 0;
    for (const auto& candidate : passing) {
      if (admitted >= config_.max_admitted) break;
      auto [agent, score, source] = best_initial_agent(candidate);
      if (!minimal_criterion(score, config_.mc_lower, config_.mc_upper)) {
        log["refused"].push_back({{"name", candidate.encoding.name()}, {"parent", candidate.parent_id},
                                  {"novelty", candidate.novelty}, {"initial_agent", source}, {"score", score},
                                  {"refused_by", refused_by(score)}});
        continue;
      }
      Pair child(next_id_++, candidate.encoding, candidate.terrain_seed, std::move(agent), iteration_);
      child.passed_minimal_criterion = true;
      child.record_score(score, config_.transfer_window);
      log["admitted"].push_back({{"id", child.id}, {"name", child.encoding.name()}, {"parent", candidate.parent_id},
                                 {"novelty", candidate.novelty}, {"initial_agent", source}, {"score", score}});
      active_.push_back(std::move(child));
      ++admitted;
      if (config_.retire_rule == "on_admission") retire_over_capacity(log);
    }
    retire_over_capacity(log);
    return log;
  }

  /// Which bound of the minimal criterion refuses `score`: "mc_lower", "mc_upper" or null.
  nlohmann::json refused_by(double score) const {
    if (minimal_criterion(score, config_.mc_lower, config_.mc_upper)) return nullptr;
    return score > config_.mc_upper ? "mc_upper" : "mc_lower";  // NaN counts as below
  }

  /// The oldest pairs retire to the archive while the active list is over capacity (first in
  /// the list: pairs are appended in creation order).
  void retire_over_capacity(nlohmann::json& log) {
    while (static_cast<int>(active_.size()) > config_.capacity) {
      log["retired"].push_back(active_.front().id);
      // An archived agent is only evaluated again (PATA-EC): let it drop training state.
      if constexpr (requires(Agent& a) { a.release_training_state(); }) active_.front().agent.release_training_state();
      archive_.push_back(std::move(active_.front()));
      active_.erase(active_.begin());
    }
  }

  std::vector<double> compute_novelty(const std::vector<Candidate>& candidates, nlohmann::json& log) {
    NoveltyInput<Encoding> in;
    in.k = config_.novelty_k;
    in.mc_lower = config_.mc_lower;
    in.mc_upper = config_.mc_upper;
    const auto all = population();
    for (const auto* p : all) in.population.push_back(p->encoding);
    for (const auto& c : candidates) in.candidates.push_back(c.encoding);
    if constexpr (Novelty::uses_agent_scores) {
      // Score matrix: every environment (population, then candidates) × every agent.
      std::vector<Cell> cells;
      for (const auto* env : all)
        for (const auto* agent : all)
          cells.push_back({&agent->agent, agent->id, &env->encoding, env->terrain_seed, env->id});
      for (const auto& c : candidates)
        for (const auto* agent : all) cells.push_back({&agent->agent, agent->id, &c.encoding, c.terrain_seed, c.key});
      const auto scores = evaluate(cells, Purpose::novelty);
      const Eigen::Index agents = static_cast<Eigen::Index>(all.size());
      in.population_scores.resize(agents, agents);
      in.candidate_scores.resize(static_cast<Eigen::Index>(candidates.size()), agents);
      std::size_t k = 0;
      for (Eigen::Index e = 0; e < agents; ++e)
        for (Eigen::Index a = 0; a < agents; ++a) in.population_scores(e, a) = scores[k++];
      for (Eigen::Index e = 0; e < in.candidate_scores.rows(); ++e)
        for (Eigen::Index a = 0; a < agents; ++a) in.candidate_scores(e, a) = scores[k++];
      // The score matrix behind PATA-EC, one row per environment (population, then candidates),
      // when asked for (it grows with the archive squared).
      if (config_.log_pata_ec_scores) {
      nlohmann::json rows = nlohmann::json::array();
      auto add_rows = [&](const Eigen::MatrixXd& m) {
        for (Eigen::Index e = 0; e < m.rows(); ++e) {
          std::vector<double> row(static_cast<std::size_t>(m.cols()));
          for (Eigen::Index a = 0; a < m.cols(); ++a) row[static_cast<std::size_t>(a)] = m(e, a);
          rows.push_back(row);
        }
      };
      add_rows(in.population_scores);
      add_rows(in.candidate_scores);
      std::vector<std::uint64_t> agent_ids;
      for (const auto* p : all) agent_ids.push_back(p->id);
      log["pata_ec_scores"] = {{"agents", agent_ids}, {"rows", rows}};
      }
    }
    auto novelty = Novelty{}(in);
    return novelty;
  }

  /// The child's initial agent: the best over all active agents of (a) the agent as it is and
  /// (b) the agent after one training step in the child environment.
  std::tuple<Agent, double, nlohmann::json> best_initial_agent(const Candidate& candidate) {
    const int iteration = iteration_;
    // Job 2s: source s as it is; job 2s + 1: source s after one training step (fine-tuned).
    std::vector<Job> jobs;
    for (const Pair& source : active_)
      for (std::uint64_t fine_tune = 0; fine_tune < 2; ++fine_tune)
        jobs.push_back({&source.agent, nullptr, candidate.encoding, candidate.terrain_seed, static_cast<int>(fine_tune),
                        Rng::stream(config_.seed, {std::uint64_t(iteration), candidate.key, source.id}, Purpose::training),
                        Rng::stream(config_.seed, {std::uint64_t(iteration), candidate.key, source.id, fine_tune},
                                    Purpose::initial_agent)});
    auto proposals = run_poet_jobs(executor_, jobs);
    std::size_t best = 0;
    for (std::size_t j = 1; j < proposals.size(); ++j)
      if (proposals[j].score > proposals[best].score) best = j;
    const Pair& source = active_[best / 2];
    nlohmann::json description{{"source", source.id}, {"fine_tuned", best % 2 == 1}};
    Agent agent = proposals[best].trained ? std::move(*proposals[best].trained) : source.agent;
    return {std::move(agent), proposals[best].score, description};
  }

  // --- 3. Transfer (Enhanced POET's rule) ----------------------------------------------------
  nlohmann::json transfer() {
    const int iteration = iteration_;
    const std::size_t n = active_.size();
    // Direct transfers: every other agent in every target environment.
    std::vector<Cell> cells;
    std::vector<std::pair<std::size_t, std::size_t>> index;  // (target, source)
    for (std::size_t t = 0; t < n; ++t)
      for (std::size_t s = 0; s < n; ++s)
        if (s != t) {
          cells.push_back({&active_[s].agent, active_[s].id, &active_[t].encoding, active_[t].terrain_seed, active_[t].id});
          index.emplace_back(t, s);
        }
    const auto direct = evaluate(cells, Purpose::transfer);
    // Sources that beat the target's recent best directly are screened in for fine-tuning.
    std::vector<std::pair<std::size_t, std::size_t>> screened;
    for (std::size_t k = 0; k < index.size(); ++k)
      if (direct[k] > active_[index[k].first].recent_best()) screened.push_back(index[k]);
    std::vector<Job> jobs;
    for (const auto& [t, s] : screened)
      jobs.push_back({&active_[s].agent, nullptr, active_[t].encoding, active_[t].terrain_seed, 1,
                      Rng::stream(config_.seed, {std::uint64_t(iteration), active_[t].id, active_[s].id}, Purpose::training),
                      Rng::stream(config_.seed, {std::uint64_t(iteration), active_[t].id, active_[s].id, 1}, Purpose::transfer)});
    auto tuned = run_poet_jobs(executor_, jobs);
    // Decide every target from the same snapshot, then adopt.
    nlohmann::json log = nlohmann::json::array();
    struct Adoption {
      std::size_t target;
      Agent agent;
      double score;
      nlohmann::json description;
    };
    std::vector<Adoption> adoptions;
    for (std::size_t t = 0; t < n; ++t) {
      const double threshold = active_[t].recent_best();
      std::optional<std::size_t> best_direct, best_tuned;
      for (std::size_t k = 0; k < index.size(); ++k)
        if (index[k].first == t && (!best_direct || direct[k] > direct[*best_direct])) best_direct = k;
      for (std::size_t k = 0; k < screened.size(); ++k)
        if (screened[k].first == t && (!best_tuned || tuned[k].score > tuned[*best_tuned].score)) best_tuned = k;
      // Enhanced POET adopts only fine-tuned proposals; a direct transfer screened its source in.
      const bool direct_adoptable = config_.transfer_rule == "direct_or_proposals";
      const double direct_score = best_direct && direct_adoptable ? direct[*best_direct]
                                                                  : -std::numeric_limits<double>::infinity();
      const double tuned_score = best_tuned ? tuned[*best_tuned].score : -std::numeric_limits<double>::infinity();
      if (std::max(direct_score, tuned_score) <= threshold) continue;
      if (tuned_score >= direct_score) {
        const std::size_t s = screened[*best_tuned].second;
        adoptions.push_back({t, *tuned[*best_tuned].trained, tuned_score,
                             {{"target", active_[t].id}, {"source", active_[s].id}, {"fine_tuned", true},
                              {"score", tuned_score}, {"threshold", threshold}}});
      } else {
        const std::size_t s = index[*best_direct].second;
        adoptions.push_back({t, active_[s].agent, direct_score,
                             {{"target", active_[t].id}, {"source", active_[s].id}, {"fine_tuned", false},
                              {"score", direct_score}, {"threshold", threshold}}});
      }
    }
    for (auto& a : adoptions) {
      active_[a.target].agent = std::move(a.agent);
      active_[a.target].record_score(a.score, config_.transfer_window);
      log.push_back(a.description);
    }
    return log;
  }

  void update_annecs() {
    for (auto& p : active_)
      if (p.passed_minimal_criterion && !p.solved && p.score() >= config_.reproduction_threshold) {
        p.solved = true;
        ++annecs_;
      }
  }

  // --- Checkpoints ---------------------------------------------------------------------------
  void write_checkpoint(const RunDirectory& dir) const {
    nlohmann::json state{{"iteration", iteration_}, {"next_id", next_id_}, {"annecs", annecs_}};
    state["active"] = nlohmann::json::array();
    state["archive"] = nlohmann::json::array();
    io::TensorFile agents;
    for (const auto& p : active_) {
      state["active"].push_back(p.state_json());
      p.agent.save(agents, "pair" + std::to_string(p.id));
    }
    for (const auto& p : archive_) {
      state["archive"].push_back(p.state_json());
      p.agent.save(agents, "pair" + std::to_string(p.id));
    }
    dir.write_checkpoint(iteration_ - 1, state, agents);
  }

  void load_state(const RunDirectory::Checkpoint& checkpoint) {
    const std::string where = (checkpoint.directory / "state.json").string();
    try {
      const auto& s = checkpoint.state;
      iteration_ = s.at("iteration").get<int>();
      next_id_ = s.at("next_id").get<std::uint64_t>();
      annecs_ = s.at("annecs").get<int>();
      auto read_pairs = [&](const nlohmann::json& list) {
        std::vector<Pair> pairs;
        for (const auto& j : list) {
          Pair p(j.at("id").get<std::uint64_t>(), Encoding::from_json(j.at("encoding").dump()),
                 j.at("terrain_seed").get<std::uint64_t>(), template_agent_, j.at("created_iteration").get<int>());
          for (double v : j.at("recent_scores")) p.recent_scores.push_back(v);
          p.passed_minimal_criterion = j.at("passed_minimal_criterion").get<bool>();
          p.solved = j.at("solved").get<bool>();
          p.agent.load(checkpoint.agents, "pair" + std::to_string(p.id));
          pairs.push_back(std::move(p));
        }
        return pairs;
      };
      active_ = read_pairs(s.at("active"));
      archive_ = read_pairs(s.at("archive"));
    } catch (const nlohmann::json::exception& e) {
      throw Error(where + ": malformed checkpoint state: " + e.what());
    } catch (const Error& e) {
      throw Error(checkpoint.directory.string() + ": " + e.what());
    }
    if (active_.empty()) throw Error(where + ": checkpoint has no active pairs");
  }

  static double seconds_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  }
  static double seconds_since(std::chrono::steady_clock::time_point a) {
    return seconds_between(a, std::chrono::steady_clock::now());
  }

  PoetConfig config_;
  Agent template_agent_;
  Exec& executor_;
  std::vector<Pair> active_;
  std::vector<Pair> archive_;
  int iteration_ = 0;
  std::uint64_t next_id_ = 0;
  int annecs_ = 0;
  bool resumed_ = false;
  std::shared_ptr<io::DirectoryLock> writer_lock_;  ///< from resume() to the end of run()
  double last_checkpoint_seconds_ = 0.0;
  Mutation mutation_;
};

}  // namespace roel
