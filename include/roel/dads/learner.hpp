#pragma once
/// DadsLearner — DADS (Sharma et al. 2020) as ROEL's agent: SAC whose reward is the DADS
/// intrinsic reward (`DadsReward`, eq. 3), plus the skill dynamics it is computed from.
///
/// One training step (paper A.1, reference dads_off):
///   1. collect `collect_steps` (500) environment steps with the skill-conditioned policy, the
///      skill drawn from the prior at each episode start (the first step also collects
///      `initial_collect_steps`, 2000, first);
///   2. train the skill dynamics for `dynamics.steps_per_iteration` (8) maximum-likelihood steps
///      on batches from the replay buffer;
///   3. `gradient_steps` (64) SAC updates, each batch relabelled with the intrinsic reward of
///      the current dynamics.
/// Its POET score (paper A.2) is the intrinsic reward per step of the deterministic policy
/// over `evaluation_episodes` (5) episodes, one prior skill per episode (or, as a setting, the
/// mean episode return).
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/json.hpp"
#include "roel/core/numerical_fault.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/settings.hpp"
#include "roel/core/types.hpp"
#include "roel/dads/dads_reward.hpp"
#include "roel/dads/skill_dynamics.hpp"
#include "roel/dads/skill_prior.hpp"
#include "roel/io/safetensors.hpp"
#include "roel/nn/mlp_io.hpp"
#include "roel/rl/episodes.hpp"
#include "roel/rl/sac_learner.hpp"

namespace roel::dads {

struct DadsLearnerConfig {
  rl::SacLearnerConfig agent = default_agent();
  SkillDynamicsConfig dynamics;  ///< observation_dim and skill_dim are filled from Env and prior
  int alternatives = 0;          ///< L; 0 enumerates a discrete prior (reference), else e.g. 100
  /// Score every stored transition once per training step (the dynamics are frozen during the
  /// SAC updates) instead of every sampled batch: the same rewards for an enumerated prior,
  /// ≈ 40% less reward work at the paper's sizes (10k stored vs 64 × 256 sampled).
  bool reward_once_per_step = true;
  /// What `score` averages over its episodes (paper A.2: "average intrinsic reward over 5
  /// episodes"): the intrinsic reward per step pooled over the episodes (`step_mean`, bounded by
  /// log D), or each episode's intrinsic return (`episode_return`, POET's form of score). The
  /// paper's account of its run decides for the first (docs/architecture.md, "Readings"): with
  /// episode returns its MC upper bound of 100 refuses almost every child.
  enum class Score { episode_return, step_mean };
  Score score = Score::step_mean;

  /// Environment steps collected before the first training step's own collection, by the
  /// untrained skill-conditioned policy (the reference's `initial_collect_steps`: 2000 in its
  /// off-policy configs); the first SAC updates then see 2000 + 500 transitions.
  int initial_collect_steps = 2000;

  /// The paper's SAC settings (A.1) as the DADS reference runs them: (512, 512), Adam 3e-4,
  /// batch 256, every 500 steps 64 updates; the entropy as dads_off.py builds TF-Agents' SAC:
  /// reward scale 1/agent_entropy = 10 and α learned from 1 (initial_log_alpha 0) towards the
  /// target entropy −|A|/2 (TF-Agents 0.4, which DADS pins) — the paper's "initial entropy
  /// coefficient α = 0.1" relative to the unscaled reward. No uniform-random warm-up.
  static rl::SacLearnerConfig default_agent() {
    rl::SacLearnerConfig c;
    c.sac.reward_scale = 10.0;
    c.sac.learn_alpha = true;
    c.sac.alpha = 1.0;
    c.warmup_steps = 0;
    c.collect_steps = 500;
    c.gradient_steps = 64;
    c.replay_capacity = 10000;
    c.evaluation_episodes = 5;
    return c;
  }

  void validate() const {
    agent.validate();
    if (alternatives < 0)
      throw Error::invalid("DadsLearnerConfig", "alternatives", alternatives, "0 (enumerate) or more");
    if (initial_collect_steps < 0)
      throw Error::invalid("DadsLearnerConfig", "initial_collect_steps", initial_collect_steps, "0 or more");
  }
};

}  // namespace roel::dads

template <>
struct roel::SettingChoices<roel::dads::DadsLearnerConfig::Score> {
  using Score = dads::DadsLearnerConfig::Score;
  static constexpr std::array<std::pair<Score, const char*>, 2> values{
      {{Score::step_mean, "step_mean"}, {Score::episode_return, "episode_return"}}};
};

namespace roel::dads {

template <Environment Env, SkillPrior Prior = DiscreteUniformPrior>
class DadsLearner {
 public:
  using Dynamics = SkillDynamics<float>;
  using Reward = DadsReward<Dynamics, Prior>;
  using Agent = rl::SacLearner<Env, Reward, Prior>;  // the prior is SAC's skill source

  DadsLearner(DadsLearnerConfig config, Prior prior, Rng& init_rng)
      : config_(prepared(std::move(config), prior)),
        prior_(prior),
        dynamics_(config_.dynamics, init_rng),
        agent_(config_.agent, init_rng,
               Reward(dynamics_, prior_, config_.alternatives,
                      Rng(mix64(init_rng.next() ^ static_cast<std::uint64_t>(Purpose::skill_prior)))),
               prior_) {}

  // The reward points at this object's dynamics: every copy and move re-points it.
  DadsLearner(const DadsLearner& other)
      : config_(other.config_), prior_(other.prior_), dynamics_(other.dynamics_), agent_(other.agent_) {
    rebind();
  }
  DadsLearner(DadsLearner&& other) noexcept
      : config_(std::move(other.config_)),
        prior_(std::move(other.prior_)),
        dynamics_(std::move(other.dynamics_)),
        agent_(std::move(other.agent_)),
        good_dynamics_(std::move(other.good_dynamics_)) {
    rebind();
  }
  DadsLearner& operator=(const DadsLearner& other) {
    if (this != &other) {
      config_ = other.config_;
      prior_ = other.prior_;
      dynamics_ = other.dynamics_;
      agent_ = other.agent_;
      good_dynamics_ = other.good_dynamics_;  // not copied: marks it absent
      rebind();
    }
    return *this;
  }
  DadsLearner& operator=(DadsLearner&& other) noexcept {
    config_ = std::move(other.config_);
    prior_ = std::move(other.prior_);
    dynamics_ = std::move(other.dynamics_);
    agent_ = std::move(other.agent_);
    good_dynamics_ = std::move(other.good_dynamics_);
    rebind();
    return *this;
  }

  const DadsLearnerConfig& config() const noexcept { return config_; }
  const Prior& prior() const noexcept { return prior_; }
  const Dynamics& skill_dynamics() const noexcept { return dynamics_; }
  Dynamics& skill_dynamics() noexcept { return dynamics_; }
  const Agent& agent() const noexcept { return agent_; }
  Agent& agent() noexcept { return agent_; }

  /// What one DADS training step did.
  struct StepReport {
    rl::TrainStepReport collection;
    double dynamics_loss = 0.0;  ///< mean −log q over the dynamics steps
    int updates = 0;
    rl::SacStatistics last_update;

    /// The numbers a run logs per step.
    nlohmann::json to_json() const {
      const bool ended = collection.episodes_finished > 0;
      return {{"dynamics_loss", dynamics_loss},
              {"intrinsic_reward", last_update.mean_reward},
              {"alpha", last_update.alpha},
              {"entropy", last_update.entropy},
              {"critic_loss", last_update.critic_loss},
              {"updates", updates},
              {"episodes", collection.episodes_finished},
              {"mean_episode_return", ended ? nlohmann::json(collection.mean_episode_return) : nlohmann::json()}};
    }
  };

  /// One DADS training step on `env` (collect, train dynamics, relabelled SAC updates).
  StepReport train_step(Env& env, Rng& rng) {
    StepReport report;
    const bool first = agent_.environment_steps() == 0;
    report.collection =
        agent_.collect(env, config_.agent.collect_steps + (first ? config_.initial_collect_steps : 0), rng);
    const auto& replay = agent_.replay();
    const auto& stored = replay.storage();
    const Eigen::Index n = replay.size();
    report.dynamics_loss = train_dynamics(stored.observations.leftCols(n), stored.next_observations.leftCols(n),
                                          stored.skills.leftCols(n), rng);
    // The dynamics stay frozen through the SAC updates: score each stored transition once.
    auto& reward = agent_.sac().reward();
    if (config_.reward_once_per_step && n >= config_.agent.sac.batch_size) reward.score_buffer(stored, n);
    report.updates = agent_.update(config_.agent.gradient_steps, rng, &report.last_update);
    reward.forget_buffer_scores();
    return report;
  }

  // --- The Learner seam (POET) -------------------------------------------------------------

  /// `steps` DADS training steps on a freshly built `env`; episodes start anew with each call.
  void train(Env& env, int steps, Rng& rng) {
    agent_.end_episode();
    for (int s = 0; s < steps; ++s) train_step(env, rng);
    agent_.end_episode();
  }

  /// Intrinsic reward per step (or mean episode return, `config.score`) of the deterministic
  /// policy over `evaluation_episodes`, each with one skill from the prior, rewards from the
  /// current (frozen) skill dynamics. Const with local buffers: safe to run concurrently.
  double score(Env& env, Rng& rng) const {
    Scorer scorer{*this, rng};
    rl::play_episodes(env, prior_.skill_dim(), config_.agent.evaluation_episodes, scorer);
    if (config_.score == DadsLearnerConfig::Score::episode_return)
      return scorer.total / static_cast<double>(config_.agent.evaluation_episodes);
    return scorer.steps > 0 ? scorer.total / static_cast<double>(scorer.steps) : 0.0;
  }

  void save(io::TensorFile& file, const std::string& prefix) const {
    agent_.save(file, prefix + ".agent");
    dynamics_.save(file, prefix + ".skill_dynamics");
    const Rng::State r = agent_.sac().reward().rng().state();
    file.metadata[prefix + ".reward_rng"] = to_json(r).dump();
  }

  void load(const io::TensorFile& file, const std::string& prefix) {
    const std::string where = "DadsLearner '" + prefix + "'";
    DadsLearner copy = *this;  // load into a copy: a bad checkpoint changes nothing
    copy.agent_.load(file, prefix + ".agent");
    copy.dynamics_.load(file, prefix + ".skill_dynamics", where);
    if (!copy.dynamics_.finite()) throw Error(where + ": the skill dynamics hold non-finite parameters or statistics");
    const auto it = file.metadata.find(prefix + ".reward_rng");
    if (it == file.metadata.end()) throw Error(where + ": reward_rng is missing");
    try {
      copy.agent_.sac().reward().rng().set_state(rng_state_from_json(parse_json(it->second, where)));
    } catch (const nlohmann::json::exception& e) {
      throw Error(where + ": malformed reward_rng: " + e.what());
    }
    *this = std::move(copy);
  }

  /// Evaluation weights: what acting and scoring need — the policy (actor) and the skill
  /// dynamics with its normalizers — without critics, optimizer moments or replay (≈ 2.5 MB at
  /// the paper's sizes, against ≈ 20 MB for `save`). The form shipped in models/.
  void save_evaluation(io::TensorFile& file, const std::string& prefix) const {
    nn::append_tensors(file, agent_.sac().actor(), prefix + ".actor");
    dynamics_.save(file, prefix + ".skill_dynamics", /*with_optimizer=*/false);
    file.metadata[prefix + ".format"] = "roel.dads_evaluation.v1";
  }
  /// Loads `save_evaluation`'s weights into this learner (the rest keeps its state); a bad file
  /// changes nothing.
  void load_evaluation(const io::TensorFile& file, const std::string& prefix) {
    const std::string where = "DadsLearner evaluation weights '" + prefix + "'";
    const auto format = file.metadata.find(prefix + ".format");
    if (format == file.metadata.end() || format->second != "roel.dads_evaluation.v1")
      throw Error::invalid(where, prefix + ".format", format == file.metadata.end() ? "(missing)" : format->second,
                           "roel.dads_evaluation.v1");
    DadsLearner copy = *this;
    nn::load_tensors(copy.agent_.sac().actor(), file, prefix + ".actor", where);
    copy.dynamics_.load(file, prefix + ".skill_dynamics", where);
    if (!copy.dynamics_.finite()) throw Error(where + ": the skill dynamics hold non-finite parameters");
    if (!copy.agent_.sac().actor().parameters().allFinite())
      throw Error(where + ": the policy holds non-finite parameters");
    *this = std::move(copy);
  }

  /// Archived pairs are only evaluated: drop the replay buffer, the SAC and skill-dynamics
  /// training buffers and the reward kernel's buffers.
  void release_training_state() {
    agent_.release_training_state();
    agent_.sac().reward().release_buffers();
    dynamics_.release_training_buffers();
    good_dynamics_.clear();
  }

  /// Faults detected since the last call, in the SAC agent and the skill dynamics.
  std::vector<NumericalFault> take_numerical_faults() { return agent_.take_numerical_faults(); }

 private:
  static DadsLearnerConfig prepared(DadsLearnerConfig config, const Prior& prior) {
    config.dynamics.observation_dim = Env::observation_dim;
    config.dynamics.skill_dim = prior.skill_dim();
    // TF-Agents ≥ 0.4's default target entropy (DADS pins 0.4.0): −|A|/2.
    if (!config.agent.sac.target_entropy) config.agent.sac.target_entropy = -0.5 * Env::action_dim;
    config.validate();
    return config;
  }
  void rebind() { agent_.sac().reward().rebind(dynamics_); }

  /// score's part of its episodes: the deterministic policy, each episode's transitions kept
  /// until it ends (a fault ends it too: scored as far as it got), then scored by the intrinsic
  /// reward of the current skill dynamics, before the next episode draws its reset.
  struct Scorer {
    const DadsLearner& learner;
    Rng& rng;
    double total = 0.0;
    std::int64_t steps = 0;
    nn::Mlp<float>::Workspace ws{};
    Matrix input{};
    std::vector<float> observations{}, next_observations{}, skills{};
    DadsRewardWorkspace<float> reward_ws{};
    Vector rewards{};

    void begin(int, Env& env, Eigen::Ref<Vector> skill) {
      env.reset(rng);
      learner.prior_.sample(rng, skill);
      observations.clear();
      next_observations.clear();
      skills.clear();
    }
    void act(ConstMatrixRef s, ConstMatrixRef z, Matrix& actions, std::span<const int>) {
      learner.agent_.sac().act_deterministic(s, z, ws, input, actions);
    }
    void transition(const rl::CopyStep& step) {
      observations.insert(observations.end(), step.observation.data(),
                          step.observation.data() + step.observation.size());
      next_observations.insert(next_observations.end(), step.next_observation.data(),
                               step.next_observation.data() + step.next_observation.size());
      skills.insert(skills.end(), step.skill.data(), step.skill.data() + step.skill.size());
    }
    void ended(int, const rl::EpisodeState&, rl::EpisodeEnd) {
      const Eigen::Index n = static_cast<Eigen::Index>(observations.size() / Env::observation_dim);
      const Eigen::Map<const Matrix> s(observations.data(), Env::observation_dim, n);
      const Eigen::Map<const Matrix> s_next(next_observations.data(), Env::observation_dim, n);
      const Eigen::Map<const Matrix> z(skills.data(), learner.prior_.skill_dim(), n);
      rewards.resize(n);
      dads_reward(learner.dynamics_, learner.prior_, s, s_next, z, learner.config_.alternatives, rng, rewards,
                  reward_ws);
      total += rewards.cast<double>().sum();
      steps += n;
    }
  };

  /// The skill-dynamics steps of one training step, checked as SAC's updates are: a non-finite
  /// loss or parameter rolls the dynamics back to its last good state (before these steps, or
  /// after the last good round), records a fault, and training goes on with the SAC updates.
  double train_dynamics(const Eigen::Ref<const Matrix>& observations, const Eigen::Ref<const Matrix>& next_observations,
                        const Eigen::Ref<const Matrix>& skills, Rng& rng) {
    auto roll_back = [&](const char* what) {
      if (!good_dynamics_.present())
        throw Error(std::string("DadsLearner: non-finite skill-dynamics ") + what +
                    " and no good state to roll back to");
      dynamics_.restore_training_state(good_dynamics_.get());
      agent_.record_numerical_fault("skill_dynamics", std::string("non-finite ") + what,
                                    "rolled back to the last good parameters");
    };
    if (!dynamics_.finite()) roll_back("parameters (before training)");
    if (!good_dynamics_.present()) dynamics_.save_training_state(good_dynamics_.store());
    const double loss =
        dynamics_.train(observations, next_observations, skills, config_.dynamics.steps_per_iteration, rng);
    if (!std::isfinite(loss) || !dynamics_.finite()) {
      roll_back(std::isfinite(loss) ? "parameters (after training)" : "loss");
      return loss;
    }
    dynamics_.save_training_state(good_dynamics_.store());
    return loss;
  }

  DadsLearnerConfig config_;
  Prior prior_;
  Dynamics dynamics_;
  Agent agent_;
  LastGood<typename Dynamics::TrainingState> good_dynamics_;
};

}  // namespace roel::dads
