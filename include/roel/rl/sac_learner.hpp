#pragma once
/// The SAC training loop of the paper (appendix A.1) and DADS' off-policy configs: collect N
/// environment steps with the current policy (paper: 500), then make M gradient steps on
/// batches sampled from the replay buffer (paper: 64); random actions during a warm-up; the
/// skill is drawn from a skill source at each episode start and kept for the episode.
#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/json.hpp"
#include "roel/core/numbers.hpp"
#include "roel/core/numerical_fault.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/exec/lanes.hpp"
#include "roel/rl/episodes.hpp"
#include "roel/rl/replay_buffer.hpp"
#include "roel/rl/reward.hpp"
#include "roel/rl/sac.hpp"

namespace roel::rl {

/// The empty skill: SAC on the extrinsic reward alone.
struct NoSkill {
  int skill_dim() const noexcept { return 0; }
  void sample(Rng&, Eigen::Ref<Vector>) const noexcept {}
};

/// The loop's sizes, defaults from the paper and DADS (ant_xy_off).
struct SacLearnerConfig {
  SacConfig sac;
  int collect_steps = 500;  ///< N: environment steps per train_step
  int gradient_steps = 64;  ///< M: SAC updates per train_step
  int warmup_steps = 2000;  ///< uniform random actions for the first steps (DADS: 2000)
  /// No gradient steps before this many environment steps (Stable-Baselines3's learning_starts);
  /// 0: updates start as soon as the replay buffer holds a batch (DADS, the paper).
  int update_after_steps = 0;
  int replay_capacity = 10000;  ///< transitions kept (DADS: 10k)
  int evaluation_episodes = 5;  ///< episodes of `score` (the POET number; paper A.2: 5)
  /// Environment copies collection steps in lockstep, one batched policy forward per step
  /// (features × copies), each copy with its own rng stream. 1 is the paper's single
  /// environment; k > 1 gives another (deterministic for a fixed k) stream of transitions.
  int environment_copies = 1;

  /// Plain SAC for small continuous-control tasks, the way SAC's paper runs them: (64, 64)
  /// networks, batch 128, learned α from 1, learning rates 1e-3, one update per environment step
  /// after 1,000 random steps, 20k replay. Swings Pendulum up (mean return > −200) in ≈ 6k steps
  /// (the SAC test and benchmark).
  static SacLearnerConfig small_control() {
    SacLearnerConfig c;
    c.sac.actor_hidden = {64, 64};
    c.sac.critic_hidden = {64, 64};
    c.sac.batch_size = 128;
    c.sac.learn_alpha = true;
    c.sac.alpha = 1.0;
    c.sac.actor_learning_rate = 1e-3;
    c.sac.critic_learning_rate = 1e-3;
    c.sac.alpha_learning_rate = 1e-3;
    c.collect_steps = 1;
    c.gradient_steps = 1;
    c.warmup_steps = 1000;
    c.replay_capacity = 20000;
    return c;
  }

  void validate() const {
    sac.validate();
    if (collect_steps <= 0)
      throw Error::invalid("SacLearnerConfig", "collect_steps", collect_steps, "a positive count");
    if (gradient_steps < 0) throw Error::invalid("SacLearnerConfig", "gradient_steps", gradient_steps, "0 or more");
    if (warmup_steps < 0) throw Error::invalid("SacLearnerConfig", "warmup_steps", warmup_steps, "0 or more");
    if (update_after_steps < 0)
      throw Error::invalid("SacLearnerConfig", "update_after_steps", update_after_steps, "0 or more");
    if (environment_copies <= 0)
      throw Error::invalid("SacLearnerConfig", "environment_copies", environment_copies, "a positive count");
    if (evaluation_episodes <= 0)
      throw Error::invalid("SacLearnerConfig", "evaluation_episodes", evaluation_episodes, "a positive count");
    if (replay_capacity < sac.batch_size)
      throw Error::invalid("SacLearnerConfig", "replay_capacity", replay_capacity,
                           "at least the batch size " + std::to_string(sac.batch_size));
  }
};

/// What one train_step did.
struct TrainStepReport {
  std::int64_t environment_steps = 0;  ///< total steps so far
  int episodes_finished = 0;           ///< episodes that ended during this train_step
  /// Mean undiscounted extrinsic return of those episodes (NaN when none ended).
  double mean_episode_return = std::numeric_limits<double>::quiet_NaN();
  int updates = 0;            ///< gradient steps made (0 until the buffer holds a batch)
  SacStatistics last_update;  ///< statistics of the last gradient step

  /// A metrics record (run/learner_run.hpp): the counts, the return (null when no episode
  /// ended) and, when updates were made, the last update's losses, α and entropy.
  nlohmann::json to_json() const {
    nlohmann::json j{
        {"environment_steps", environment_steps},
        {"episodes_finished", episodes_finished},
        {"episode_return", std::isfinite(mean_episode_return) ? nlohmann::json(mean_episode_return) : nlohmann::json()},
        {"updates", updates}};
    if (updates > 0) {
      j["critic_loss"] = last_update.critic_loss;
      j["actor_loss"] = last_update.actor_loss;
      j["alpha"] = last_update.alpha;
      j["entropy"] = last_update.entropy;
      j["mean_q"] = last_update.mean_q;
    }
    return j;
  }
};

/// SAC trained on an environment by the collect-then-update loop.
/// @tparam Env the environment (a model of `Environment`)
/// @tparam R the reward policy SAC optimizes (`ExtrinsicReward`, `DadsReward`)
/// @tparam Skills the skill source drawn from at each episode start (`NoSkill`: plain SAC)
template <Environment Env, Reward R = ExtrinsicReward, SkillSource Skills = NoSkill>
class SacLearner {
 public:
  SacLearner(SacLearnerConfig config, Rng& init_rng, R reward = R{}, Skills skills = Skills{})
      : config_((config.validate(), std::move(config))),
        skills_(std::move(skills)),
        sac_(Env::observation_dim, skill_dim_checked(skills_), Env::action_dim, config_.sac, init_rng,
             std::move(reward)),
        replay_(config_.replay_capacity, Env::observation_dim, skills_.skill_dim(), Env::action_dim),
        batch_(replay_.make_batch(config_.sac.batch_size)) {}

  /// Collects `collect_steps` transitions on `env` (continuing the current episode), then makes
  /// `gradient_steps` SAC updates. Resets, skills, exploration and replay sampling draw from `rng`.
  TrainStepReport train_step(Env& env, Rng& rng) {
    TrainStepReport report = collect(env, config_.collect_steps, rng);
    report.updates = update(config_.gradient_steps, rng, &report.last_update);
    return report;
  }

  /// Adds `steps` transitions from `env` to the replay buffer, continuing the current episode
  /// (random actions during the warm-up, then the stochastic policy).
  TrainStepReport collect(Env& env, int steps, Rng& rng) {
    bind_collection(env, rng);
    TrainStepReport report;
    Collector collector{*this, rng, report};
    // environment_copies > 1: each round steps every copy once (the last round only as many as
    // `steps` leaves), with one batched policy forward for all of them.
    const int k = collection_.batch.copies();
    for (int collected = 0; collected < steps;) {
      const int m = std::min(k, steps - collected);
      collection_.batch.round(collector, m, /*begin_episodes=*/true);
      collected += m;
    }
    report.environment_steps = environment_steps_;
    if (report.episodes_finished > 0)
      report.mean_episode_return = collector.finished_return_sum / report.episodes_finished;
    return report;
  }

  /// `count` SAC updates on batches sampled from the replay buffer (none until it holds a
  /// batch); returns how many were made, and the last one's statistics in `last`.
  ///
  /// A round of updates is checked: each update's losses and gradients, then every parameter.
  /// On a non-finite number the SAC rolls back to its state after the last good round (or the
  /// start of this one), a fault is recorded, and the round ends early; training goes on.
  int update(int count, Rng& rng, SacStatistics* last = nullptr) {
    if (replay_.size() < config_.sac.batch_size || environment_steps_ < config_.update_after_steps) return 0;
    if (batch_.size() != config_.sac.batch_size) batch_ = replay_.make_batch(config_.sac.batch_size);
    if (!sac_.finite()) roll_back("parameters (before updates)");
    if (!good_.present()) sac_.save_training_state(good_.store());
    for (int u = 0; u < count; ++u) {
      replay_.sample(rng, batch_);
      const SacStatistics stats = sac_.update(batch_);
      if (last != nullptr) *last = stats;
      if (!stats.finite()) {
        roll_back(stats.fault != nullptr ? stats.fault : "update statistics");
        return u;
      }
    }
    if (!sac_.finite()) {
      roll_back("parameters (after updates)");
      return count;
    }
    sac_.save_training_state(good_.store());
    return count;
  }

  /// Faults detected since the last call (POET logs them in the iteration's metrics line).
  std::vector<NumericalFault> take_numerical_faults() { return faults_.take(); }
  /// Records a fault detected by a part outside this class (DADS' skill dynamics).
  void record_numerical_fault(std::string component, std::string detail, std::string action) {
    faults_.record({std::move(component), std::move(detail), std::move(action), environment_steps_});
  }

  /// Mean undiscounted return of the deterministic policy tanh(μ(s, z)) over `episodes`
  /// episodes (each until terminated or truncated), skills drawn per episode. Resets `env`: if it
  /// is the training environment, the next train_step starts a fresh episode.
  double evaluate(Env& env, int episodes, Rng& rng) {
    if (episodes <= 0) throw Error::invalid("SacLearner::evaluate", "episodes", episodes, "a positive count");
    if (collection_.batch.plays_on(env)) collection_.batch.stop(0);
    struct Evaluator {
      SacLearner& learner;
      Rng& rng;
      double total = 0.0;
      void begin(int, Env& e, Eigen::Ref<Vector> skill) {
        e.reset(rng);
        learner.skills_.sample(rng, skill);
      }
      void act(ConstMatrixRef observations, ConstMatrixRef skills, Matrix& actions, std::span<const int>) {
        actions = learner.sac_.act(observations, skills, rng, /*deterministic=*/true);
      }
      void transition(const CopyStep& step) { total += step.result.reward; }
    } evaluator{*this, rng};
    play_episodes(env, skills_.skill_dim(), episodes, evaluator);
    return evaluator.total / episodes;
  }

  // --- The Learner seam (POET) -------------------------------------------------------------

  /// `steps` train_steps on a freshly built `env`: episodes start anew with each call.
  void train(Env& env, int steps, Rng& rng) {
    end_episode();
    for (int s = 0; s < steps; ++s) train_step(env, rng);
    end_episode();
  }

  /// Forgets the running episode: the next collection resets its environment first.
  void end_episode() noexcept {
    collection_.clear();
    journal_.pending = false;
  }

  /// POET's score: mean extrinsic return of the deterministic policy over
  /// `evaluation_episodes`, skills drawn per episode. Const and free of shared buffers, so one
  /// agent can be scored in many environments at once.
  double score(Env& env, Rng& rng) const {
    Scorer scorer{*this, rng};  // one sum over every step of every episode (the order POET's scores were made in)
    play_episodes(env, skills_.skill_dim(), config_.evaluation_episodes, scorer);
    return scorer.total / config_.evaluation_episodes;
  }

  /// One episode of the deterministic policy on `env` (reset from `rng`, a skill drawn from
  /// it): the undiscounted extrinsic return. Const, so episodes can run in parallel, each on
  /// its own environment and stream (a learning curve's evaluation).
  double episode_return(Env& env, Rng& rng) const {
    Scorer scorer{*this, rng};
    play_episodes(env, skills_.skill_dim(), 1, scorer);
    return scorer.total;
  }

  /// Complete learner state under `prefix`: SAC, replay buffer, counters, and the training
  /// episode in progress (one environment): the stream its reset drew from and the actions
  /// since, so that `load` + the next `collect` continue it in a freshly built environment —
  /// a run checkpointed mid-episode resumes exactly (the environment must be deterministic).
  void save(io::TensorFile& file, const std::string& prefix) const {
    sac_.save(file, prefix + ".sac");
    replay_.save(file, prefix + ".replay");
    file.metadata[prefix + ".environment_steps"] = std::to_string(environment_steps_);
    // One environment only: the episode running, or the loaded one not yet rebuilt.
    const bool running =
        collection_.streams.empty() && !collection_.batch.empty() && collection_.batch.state(0).running;
    if (running || journal_.pending) {
      const Vector& skill = journal_.skill;
      file.metadata[prefix + ".episode"] = nlohmann::json{
          {"reset_rng", to_json(journal_.reset_rng.state())},
          {"skill", std::vector<float>(skill.data(), skill.data() + skill.size())},
          {"step", journal_.step},
          {"return", journal_.episode_return}}.dump();
      const auto n = static_cast<std::int64_t>(journal_.actions.size()) / Env::action_dim;
      file.tensors.push_back({prefix + ".episode_actions", {n, Env::action_dim}, journal_.actions});
    }
    // Faults not yet reported travel with the agent (e.g. between processes).
    if (!faults_.empty()) file.metadata[prefix + ".numerical_faults"] = faults_.dump();
  }
  void load(const io::TensorFile& file, const std::string& prefix) {
    const std::string where = "SacLearner '" + prefix + "'";
    const auto steps = file.metadata.find(prefix + ".environment_steps");
    if (steps == file.metadata.end()) throw Error(where + ": environment_steps is missing");
    Sac<R> sac = sac_;
    ReplayBuffer replay = replay_;
    sac.load(file, prefix + ".sac", where);
    replay.load(file, prefix + ".replay", where);
    if (!sac.finite()) throw Error(where + ": the SAC state holds non-finite parameters or optimizer moments");
    NumericalFaultLog faults;
    if (const auto f = file.metadata.find(prefix + ".numerical_faults"); f != file.metadata.end()) {
      try {
        faults.parse(f->second);
      } catch (const nlohmann::json::exception& e) {
        throw Error::invalid(where, "numerical_faults", f->second.substr(0, 80),
                             std::string("a JSON list of faults (") + e.what() + ")");
      }
    }
    const auto parsed_count = parse_count(steps->second);  // the whole text: "-1 junk" is no count
    if (!parsed_count) throw Error::invalid(where, "environment_steps", steps->second, "a non-negative integer");
    const std::int64_t count = *parsed_count;
    // The episode in progress, if the checkpoint was taken during one.
    bool journaled = false;
    Rng reset_rng;
    Vector skill = Vector::Zero(skills_.skill_dim());
    std::int64_t step = 0;
    double episode_return = 0.0;
    std::vector<float> actions;
    if (const auto e = file.metadata.find(prefix + ".episode"); e != file.metadata.end()) {
      const io::Tensor* a = file.find(prefix + ".episode_actions");
      try {
        const auto j = parse_json(e->second, where);
        reset_rng.set_state(rng_state_from_json(j.at("reset_rng")));
        const auto z = j.at("skill").get<std::vector<float>>();
        if (static_cast<Eigen::Index>(z.size()) != skill.size())
          throw Error::invalid(where, "episode.skill", z.size(), "a skill of width " + std::to_string(skill.size()));
        skill = Eigen::Map<const Vector>(z.data(), skill.size());
        step = j.at("step").get<std::int64_t>();
        episode_return = j.at("return").get<double>();
      } catch (const nlohmann::json::exception& ex) {
        throw Error::invalid(where, "episode", e->second.substr(0, 80),
                             std::string("the episode in progress (") + ex.what() + ")");
      }
      if (a == nullptr || a->shape.size() != 2 || a->shape[1] != Env::action_dim || a->shape[0] < step)
        throw Error::invalid(where, "episode_actions", a == nullptr ? "(missing)" : std::to_string(a->element_count()),
                             "the episode's actions, steps × " + std::to_string(Env::action_dim));
      actions = a->data;
      journaled = true;
    }
    sac_ = std::move(sac);
    replay_ = std::move(replay);
    environment_steps_ = count;
    faults_ = std::move(faults);
    good_.clear();
    collection_.clear();
    journal_ = {reset_rng, std::move(actions), std::move(skill), step, episode_return, journaled};
  }

  /// Drops what only training needs (the replay buffer's storage, the update buffers, the
  /// last good state): POET calls it when a pair retires to the archive, where its agent is
  /// only ever evaluated. Training again later still works: each buffer is made anew on use.
  void release_training_state() {
    replay_.release();
    batch_ = TransitionBatch();
    sac_.release_update_buffers();
    good_.clear();
  }

  Sac<R>& sac() noexcept { return sac_; }
  const Sac<R>& sac() const noexcept { return sac_; }
  const ReplayBuffer& replay() const noexcept { return replay_; }
  const SacLearnerConfig& config() const noexcept { return config_; }
  Skills& skills() noexcept { return skills_; }
  std::int64_t environment_steps() const noexcept { return environment_steps_; }

 private:
  /// The deterministic policy's episodes summed step by step (score, episode_return): const,
  /// with its own buffers and its own copy of the skill source per episode.
  struct Scorer {
    const SacLearner& learner;
    Rng& rng;
    double total = 0.0;
    nn::Mlp<float>::Workspace ws{};
    Matrix input{};
    void begin(int, Env& e, Eigen::Ref<Vector> skill) {
      e.reset(rng);
      Skills skills = learner.skills_;
      skills.sample(rng, skill);
    }
    void act(ConstMatrixRef observations, ConstMatrixRef skills, Matrix& actions, std::span<const int>) {
      learner.sac_.act_deterministic(observations, skills, ws, input, actions);
    }
    void transition(const CopyStep& step) { total += step.result.reward; }
  };

  /// Collection's part of its episodes: resets, skills and warm-up actions from the loop's
  /// stream (one environment) or each copy's own (environment copies), the stochastic policy
  /// after the warm-up; used steps go to the replay buffer, faults to the log. With one
  /// environment the episode is journaled (its reset stream and actions) for checkpoints.
  struct Collector {
    SacLearner& learner;
    Rng& rng;
    TrainStepReport& report;
    double finished_return_sum = 0.0;

    bool journaled() const noexcept { return learner.collection_.streams.empty(); }
    Rng& stream(int c) { return journaled() ? rng : learner.collection_.streams[static_cast<std::size_t>(c)]; }
    void begin(int c, Env& e, Eigen::Ref<Vector> skill) {
      if (journaled()) {
        learner.journal_.reset_rng = rng;
        learner.journal_.actions.clear();
      }
      e.reset(stream(c));
      learner.skills_.sample(stream(c), skill);
    }
    void choose(int c, std::int64_t step, ConstVectorRef, Eigen::Ref<Vector> skill) {
      if constexpr (ResamplingSkillSource<Skills>)
        if (learner.skills_.resample_now(step, stream(c))) learner.skills_.sample(stream(c), skill);
    }
    /// The policy for the round (one batched forward, if any copy is past the warm-up), then
    /// uniform actions for the copies still in it, each from its copy's stream.
    void act(ConstMatrixRef observations, ConstMatrixRef skills, Matrix& actions, std::span<const int> copies) {
      const auto n = static_cast<std::int64_t>(copies.size());
      const int warmup = learner.config_.warmup_steps;
      std::int64_t steps = learner.environment_steps_;  // as each copy's step will count it
      if (steps + n > warmup)
        actions = learner.sac_.act(observations, skills, rng, /*deterministic=*/false);
      else
        actions.resize(Env::action_dim, n);
      for (Eigen::Index i = 0; i < n; ++i)
        if (steps++ < warmup)
          for (Eigen::Index r = 0; r < actions.rows(); ++r)
            actions(r, i) = static_cast<float>(stream(copies[static_cast<std::size_t>(i)]).uniform(-1.0, 1.0));
    }
    void transition(const CopyStep& step) {
      if (journaled()) {  // the journal is the episode as far as it has run: a save writes it as is
        auto& journal = learner.journal_;
        journal.actions.insert(journal.actions.end(), step.action.data(), step.action.data() + step.action.size());
        journal.skill = step.skill;
        journal.step = learner.collection_.batch.state(step.copy).step;
        journal.episode_return = learner.collection_.batch.state(step.copy).episode_return;
      }
      learner.replay_.add(step.observation, step.skill, step.action, step.result.reward, step.next_observation,
                          step.result.terminated);
      ++learner.environment_steps_;
    }
    /// A non-finite observation or reward (a simulator fault): the transition is not stored and
    /// the copy's episode restarts at its next step.
    void ended(int, const EpisodeState& state, EpisodeEnd why) {
      switch (why) {
        case EpisodeEnd::terminated:
        case EpisodeEnd::truncated:
          finished_return_sum += state.episode_return;
          ++report.episodes_finished;
          break;
        case EpisodeEnd::step_limit: break;
        case EpisodeEnd::non_finite_observation_before_step:
          learner.record_environment_fault("observation after reset");
          break;
        case EpisodeEnd::non_finite_observation:
          ++learner.environment_steps_;
          learner.record_environment_fault("observation");
          break;
        case EpisodeEnd::non_finite_reward:
          ++learner.environment_steps_;
          learner.record_environment_fault("reward");
          break;
      }
    }
  };

  static int skill_dim_checked(Skills& skills) {
    const int d = skills.skill_dim();
    if (d < 0) throw Error::invalid("SacLearner", "skill_dim", d, "0 or more");
    return d;
  }
  void record_environment_fault(const char* what) {
    faults_.record({"environment", std::string("non-finite ") + what, "transition dropped, episode restarted",
                    environment_steps_});
  }

  void roll_back(const char* what) {
    if (!good_.present())
      throw Error("SacLearner: non-finite " + std::string(what) + " and no good state to roll back to");
    sac_.restore_training_state(good_.get());
    faults_.record({"sac", std::string("non-finite ") + what,
                    "rolled back to the last good parameters (" + std::to_string(sac_.updates()) + " updates)",
                    environment_steps_});
  }

  /// Binds the collection to `env` when it comes in (copy 0; the run's environment): with
  /// environment copies, the replicas and each copy's stream; with one environment, the
  /// checkpointed episode rebuilt in it, if one was loaded.
  void bind_collection(Env& env, Rng& rng) {
    const int k = config_.environment_copies;
    if (collection_.batch.plays_on(env) && collection_.batch.copies() == k) return;
    collection_.clear();
    if (k == 1) {
      collection_.batch = EpisodeBatch<Env>({&env}, skills_.skill_dim());
      if (journal_.pending) replay_episode(env);
      return;
    }
    if constexpr (!ReplicableEnvironment<Env>) {
      throw Error::invalid("SacLearnerConfig", "environment_copies", k,
                           "1 for an environment that is neither copyable nor has replica()");
    } else {
      collection_.replicas.reserve(static_cast<std::size_t>(k - 1));
      for (int c = 1; c < k; ++c) collection_.replicas.push_back(replicate(env));
      // Each copy's resets, skills and warm-up actions come from its own stream.
      for (int c = 0; c < k; ++c)
        collection_.streams.push_back(Rng(mix64(rng.next() ^ (0xC0B1E5ull + static_cast<std::uint64_t>(c)))));
      std::vector<Env*> environments{&env};
      for (auto& e : collection_.replicas) environments.push_back(&e);
      collection_.batch = EpisodeBatch<Env>(std::move(environments), skills_.skill_dim());
    }
  }

  /// Rebuilds the journaled episode in `env`: the same reset, then the same actions. The last
  /// observation must be the one the replay buffer holds for the episode's last transition.
  void replay_episode(Env& env) {
    Rng rng = journal_.reset_rng;
    env.reset(rng);
    const auto& actions = journal_.actions;
    const Eigen::Index steps = static_cast<Eigen::Index>(actions.size()) / Env::action_dim;
    for (Eigen::Index t = 0; t < steps; ++t)
      env.step(Eigen::Map<const Vector>(actions.data() + t * Env::action_dim, Env::action_dim));
    if (steps > 0 && replay_.size() > 0) {
      const auto last = static_cast<Eigen::Index>((replay_.added() - 1) % replay_.capacity());
      if (!(env.observation() == replay_.storage().next_observations.col(last)))
        throw Error(
            "SacLearner: the episode in progress could not be rebuilt: the environment is not the one "
            "checkpointed, or not deterministic (its last observation differs)");
    }
    collection_.batch.continue_episode(0, {true, journal_.step, journal_.episode_return}, journal_.skill);
    journal_.pending = false;
  }

  /// The collection's episodes: a lockstep batch over the training environment (copy 0) and,
  /// with environment copies, its replicas. Transient: a copied learner starts without it, as
  /// after end_episode().
  struct Collection {
    EpisodeBatch<Env> batch;
    std::vector<Env> replicas;  ///< copies 1 … k−1 (copy 0 is the training environment)
    std::vector<Rng> streams;   ///< each copy's stream with copies; empty: the loop's own stream
    Collection() = default;
    Collection(const Collection&) {}
    Collection(Collection&&) noexcept = default;
    Collection& operator=(const Collection&) {
      clear();
      return *this;
    }
    Collection& operator=(Collection&&) noexcept = default;
    void clear() noexcept {
      batch = EpisodeBatch<Env>();
      replicas.clear();
      streams.clear();
    }
  };
  /// The one-environment training episode as a checkpoint keeps it: the stream its reset drew
  /// from, its actions since and where it stands (skill, step, return; kept current by every
  /// step), so that a run checkpointed mid-episode continues it in a freshly
  /// built environment (replay_episode); `pending` once loaded, until rebuilt.
  struct Journal {
    Rng reset_rng;
    std::vector<float> actions;
    Vector skill;
    std::int64_t step = 0;
    double episode_return = 0.0;
    bool pending = false;
  };
  Collection collection_;
  Journal journal_;

  SacLearnerConfig config_;
  Skills skills_;
  Sac<R> sac_;
  ReplayBuffer replay_;
  TransitionBatch batch_;
  std::int64_t environment_steps_ = 0;
  LastGood<typename Sac<R>::TrainingState> good_;
  NumericalFaultLog faults_;
};

}  // namespace roel::rl
