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
/// @tparam Novelty  a Novelty: PataEc (ROEL) or EncodingDistance (original POET)
/// @tparam Exec     a PoetExecutor: SerialExecutor, ThreadExecutor, MpiExecutor, ... (runs the
///                  independent jobs, given as data: PoetJob, see exec/jobs.hpp)
///
/// The loop builds the job batches and applies decisions; the rules that decide are pure
/// functions of scores (poet/reproduction.hpp, poet/transfer.hpp, poet/annecs.hpp), the metrics
/// lines and checkpoints have their schemas in poet/metrics.hpp and poet/checkpoint.hpp.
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
#include "roel/exec/jobs.hpp"
#include "roel/exec/threads.hpp"
#include "roel/io/directory_lock.hpp"
#include "roel/io/run_directory.hpp"
#include "roel/poet/annecs.hpp"
#include "roel/poet/checkpoint.hpp"
#include "roel/poet/config.hpp"
#include "roel/poet/ea_pair.hpp"
#include "roel/poet/metrics.hpp"
#include "roel/poet/novelty.hpp"
#include "roel/poet/reproduction.hpp"
#include "roel/poet/transfer.hpp"

namespace roel::poet {

template <EvolvableEnvironment Env, class Agent, class Novelty = PataEc, class Exec = exec::ThreadExecutor>
requires Learner<Agent, Env> && roel::Novelty<Novelty, typename Env::Encoding> && PoetExecutor<Exec, Env, Agent>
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
    std::optional<io::RunDirectory> dir;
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
      if (on_iteration)
        on_iteration(line);
      else
        progress.update(iteration_, status_text());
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
  static POET resume(const std::filesystem::path& run_dir, Agent agent_template, Exec& executor, int iterations = 0) {
    io::RunDirectory dir(run_dir);
    if (!std::filesystem::exists(dir.config_path()))
      throw Error(run_dir.string() + ": holds no run to resume (no config.json); start a new run there");
    // Before anything is read to change: a second process must leave the run as it is.
    auto lock = std::make_shared<io::DirectoryLock>(run_dir);
    const nlohmann::json stored = dir.read_config();
    if (!stored.contains("poet")) throw Error(dir.config_path().string() + ": no 'poet' settings");
    PoetConfig config = PoetConfig::from_json(stored.at("poet"), dir.config_path().string());
    if (const auto novelty = stored.find("novelty"); novelty == stored.end() || *novelty != Novelty::name)
      throw Error::invalid(dir.config_path().string(), "novelty",
                           novelty == stored.end() ? std::string("(missing)") : novelty->dump(),
                           std::string("'") + Novelty::name + "' (the novelty this program runs)");
    if (iterations < 0)
      throw Error::invalid(run_dir.string(), "iterations", iterations,
                           "a positive number to run to (0 keeps the run's own)");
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
    const auto t0 = std::chrono::steady_clock::now();
    std::optional<ReproductionRecord> reproduction;
    if (iteration_ > 0 && iteration_ % config_.reproduce_every == 0) reproduction = reproduce();
    const auto t1 = std::chrono::steady_clock::now();
    optimize();
    const auto t2 = std::chrono::steady_clock::now();
    std::optional<std::vector<TransferRecord>> transfers;
    if (active_.size() > 1 && iteration_ % config_.transfer_every == 0) transfers = transfer();
    const auto t3 = std::chrono::steady_clock::now();
    update_annecs();
    // Numerical faults the agents detected and rolled back from (core/numerical_fault.hpp).
    nlohmann::json faults = nlohmann::json::array();
    if constexpr (requires(Agent & a) { a.take_numerical_faults(); })
      for (auto& p : active_)
        for (const auto& fault : p.agent.take_numerical_faults()) faults.push_back(fault_json(fault, p.id));
    const nlohmann::json line = iteration_metrics(
        iteration_, reproduction, transfers, faults, active_, archive_, annecs_,
        {seconds_between(t0, t1), seconds_between(t1, t2), seconds_between(t2, t3), last_checkpoint_seconds_});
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
    const auto results = exec::run_poet_jobs(executor_, jobs);
    for (std::size_t i = 0; i < active_.size(); ++i) active_[i].record_score(results[i].score, config_.transfer_window);
  }

  // --- Evaluation cells ----------------------------------------------------------------------
  using Job = exec::PoetJob<Env, Agent>;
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
    for (const auto& r : exec::run_poet_jobs(executor_, jobs)) scores.push_back(r.score);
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
  };

  ReproductionRecord reproduce() {
    ReproductionRecord log;
    std::vector<double> scores;
    for (const auto& p : active_) scores.push_back(p.score());
    const std::vector<std::size_t> eligible = eligible_parents(scores, config_.reproduction_threshold);
    for (std::size_t i : eligible) log.eligible.push_back(active_[i].id);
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
      const auto bound = refused_by(parent_scores[i], config_.mc_lower, config_.mc_upper);
      log.candidates.push_back({candidates[i].encoding.name(), candidates[i].parent_id, parent_scores[i], bound});
      if (!bound) passing.push_back(candidates[i]);
    }
    if (passing.empty()) return log;

    const std::vector<double> novelty = compute_novelty(passing, log);
    int admitted = 0;
    for (std::size_t i : admission_order(novelty)) {
      if (admitted >= config_.max_admitted) break;
      const Candidate& candidate = passing[i];
      auto [decision, agent] = offer_admission(candidate);
      const Pair& source = active_[decision.initial_agent.source];
      AdmissionRecord record{
          std::nullopt, candidate.encoding.name(),         candidate.parent_id,          novelty[i],
          source.id,    decision.initial_agent.fine_tuned, decision.initial_agent.score, decision.refused_by};
      if (!decision.admitted()) {
        log.refused.push_back(std::move(record));
        continue;
      }
      Pair child(next_id_++, candidate.encoding, candidate.terrain_seed, std::move(agent), iteration_);
      child.passed_minimal_criterion = true;
      child.record_score(decision.initial_agent.score, config_.transfer_window);
      record.id = child.id;
      log.admitted.push_back(std::move(record));
      active_.push_back(std::move(child));
      ++admitted;
      if (config_.retire_rule == "on_admission") retire_over_capacity(log);
    }
    retire_over_capacity(log);
    return log;
  }

  /// The oldest pairs retire to the archive while the active list is over capacity (first in
  /// the list: pairs are appended in creation order).
  void retire_over_capacity(ReproductionRecord& log) {
    for (std::size_t n = retirements(active_.size(), config_.capacity); n > 0; --n) {
      log.retired.push_back(active_.front().id);
      // An archived agent is only evaluated again (PATA-EC): let it drop training state.
      if constexpr (requires(Agent & a) { a.release_training_state(); }) active_.front().agent.release_training_state();
      archive_.push_back(std::move(active_.front()));
      active_.erase(active_.begin());
    }
  }

  /// The candidates' novelty, after the evaluations the Novelty policy declares.
  std::vector<double> compute_novelty(const std::vector<Candidate>& candidates, ReproductionRecord& log) {
    NoveltyInput<Encoding> in;
    in.k = config_.novelty_k;
    in.mc_lower = config_.mc_lower;
    in.mc_upper = config_.mc_upper;
    const auto all = population();
    for (const auto* p : all) in.population.push_back(p->encoding);
    for (const auto& c : candidates) in.candidates.push_back(c.encoding);
    if constexpr (Novelty::evaluations == NoveltyEvaluations::every_agent_in_every_environment) {
      std::vector<Cell> cells;
      for (const NoveltyCell& cell : in.score_cells()) {
        const auto* agent = all[cell.agent];
        if (cell.environment < all.size()) {
          const auto* env = all[cell.environment];
          cells.push_back({&agent->agent, agent->id, &env->encoding, env->terrain_seed, env->id});
        } else {
          const Candidate& c = candidates[cell.environment - all.size()];
          cells.push_back({&agent->agent, agent->id, &c.encoding, c.terrain_seed, c.key});
        }
      }
      in.set_scores(evaluate(cells, Purpose::novelty));
      // The score matrix behind PATA-EC, when asked for (it grows with the archive squared).
      if (config_.log_pata_ec_scores) {
        ScoreMatrixRecord matrix{{}, in.population_scores, in.candidate_scores};
        for (const auto* p : all) matrix.agents.push_back(p->id);
        log.pata_ec_scores = std::move(matrix);
      }
    }
    return Novelty{}(in);
  }

  /// Offers `candidate` admission: its initial agent is the best over all active agents of (a)
  /// the agent as it is and (b) the agent after one training step in the child environment.
  std::pair<AdmissionDecision, Agent> offer_admission(const Candidate& candidate) {
    const int iteration = iteration_;
    // Job 2s: source s as it is; job 2s + 1: source s after one training step (fine-tuned).
    std::vector<Job> jobs;
    for (const Pair& source : active_)
      for (std::uint64_t fine_tune = 0; fine_tune < 2; ++fine_tune)
        jobs.push_back(
            {&source.agent, nullptr, candidate.encoding, candidate.terrain_seed, static_cast<int>(fine_tune),
             Rng::stream(config_.seed, {std::uint64_t(iteration), candidate.key, source.id}, Purpose::training),
             Rng::stream(config_.seed, {std::uint64_t(iteration), candidate.key, source.id, fine_tune},
                         Purpose::initial_agent)});
    auto proposals = exec::run_poet_jobs(executor_, jobs);
    std::vector<double> scores;
    for (const auto& p : proposals) scores.push_back(p.score);
    const AdmissionDecision decision = admission(best_initial_agent(scores), config_.mc_lower, config_.mc_upper);
    auto& best = proposals[2 * decision.initial_agent.source + (decision.initial_agent.fine_tuned ? 1 : 0)];
    Agent agent = best.trained ? std::move(*best.trained) : active_[decision.initial_agent.source].agent;
    return {decision, std::move(agent)};
  }

  // --- 3. Transfer (Enhanced POET's rule) ----------------------------------------------------
  std::vector<TransferRecord> transfer() {
    const int iteration = iteration_;
    const std::size_t n = active_.size();
    // Direct transfers: every other agent in every target environment.
    std::vector<Cell> cells;
    for (std::size_t t = 0; t < n; ++t)
      for (std::size_t s = 0; s < n; ++s)
        if (s != t)
          cells.push_back(
              {&active_[s].agent, active_[s].id, &active_[t].encoding, active_[t].terrain_seed, active_[t].id});
    const auto scores = evaluate(cells, Purpose::transfer);
    Eigen::MatrixXd direct = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n),
                                                       std::numeric_limits<double>::quiet_NaN());
    std::size_t k = 0;
    for (std::size_t t = 0; t < n; ++t)
      for (std::size_t s = 0; s < n; ++s)
        if (s != t) direct(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(s)) = scores[k++];
    std::vector<double> thresholds;
    for (const auto& p : active_) thresholds.push_back(p.recent_best());
    // Sources that beat the target's recent best directly are fine-tuned there.
    const auto screened = screened_for_fine_tuning(direct, thresholds);
    std::vector<Job> jobs;
    for (const auto& [t, s] : screened)
      jobs.push_back(
          {&active_[s].agent, nullptr, active_[t].encoding, active_[t].terrain_seed, 1,
           Rng::stream(config_.seed, {std::uint64_t(iteration), active_[t].id, active_[s].id}, Purpose::training),
           Rng::stream(config_.seed, {std::uint64_t(iteration), active_[t].id, active_[s].id, 1}, Purpose::transfer)});
    auto tuned = exec::run_poet_jobs(executor_, jobs);
    std::vector<double> tuned_scores;
    for (const auto& r : tuned) tuned_scores.push_back(r.score);
    const TransferRule rule =
        config_.transfer_rule == "direct_or_proposals" ? TransferRule::direct_or_proposals : TransferRule::proposals;
    // Every target decided from the same scores, then all adopt.
    const auto decisions = transfer_decisions(direct, thresholds, screened, tuned_scores, rule);
    std::vector<std::pair<std::size_t, Agent>> adopted;
    std::vector<TransferRecord> log;
    for (const auto& d : decisions) {
      adopted.emplace_back(d.target, d.fine_tuned ? *tuned[d.proposal].trained : active_[d.source].agent);
      log.push_back({active_[d.target].id, active_[d.source].id, d.fine_tuned, d.score, d.threshold});
    }
    for (std::size_t i = 0; i < decisions.size(); ++i) {
      active_[adopted[i].first].agent = std::move(adopted[i].second);
      active_[adopted[i].first].record_score(decisions[i].score, config_.transfer_window);
    }
    return log;
  }

  void update_annecs() {
    std::vector<AnnecsEntry> entries;
    for (const auto& p : active_) entries.push_back({p.passed_minimal_criterion, p.solved, p.score()});
    for (std::size_t i : annecs_increments(entries, config_.reproduction_threshold)) {
      active_[i].solved = true;
      ++annecs_;
    }
  }

  // --- Checkpoints ---------------------------------------------------------------------------
  void write_checkpoint(const io::RunDirectory& dir) const {
    const auto [state, agents] = checkpoint_contents(iteration_, next_id_, annecs_, active_, archive_);
    dir.write_checkpoint(iteration_ - 1, state, agents);
  }

  void load_state(const io::RunDirectory::Checkpoint& checkpoint) {
    auto state = read_poet_state<Encoding>(checkpoint, template_agent_);
    iteration_ = state.iteration;
    next_id_ = state.next_id;
    annecs_ = state.annecs;
    active_ = std::move(state.active);
    archive_ = std::move(state.archive);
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

}  // namespace roel::poet
