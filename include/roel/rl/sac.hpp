#pragma once
/// Maximum-entropy Soft Actor-Critic (Haarnoja et al. 2018) as DADS uses it: a tanh-Gaussian
/// actor π(a|s, z) and twin critics Q_j(s, z, a) with Polyak-averaged target copies, entropy
/// temperature α fixed (the paper's 0.1) or learned against a target entropy, and the reward as
/// a policy class (`ExtrinsicReward`, `DadsReward`), so SAC is written once.
///
/// Each update, on a batch of n transitions (all matrices features × n, one GEMM per layer):
///   r  ← Reward::relabel(batch)
///   y  = scale·r + γ·(1 − terminated)·(min_j Q̄_j(s', z, a') − α·log π(a'|s', z)),
///        a' ~ π(·|s', z)                                                    (SAC eq. 3/5)
///   L_Q = Σ_j mean (Q_j(s, z, a) − y)²                                     (critics)
///   L_π = mean (α·log π(ã|s, z) − min_j Q_j(s, z, ã)), ã = tanh(μ + σ·ε)   (eq. 7, 17)
///   L_α = −mean log α·(log π(ã|s, z) + H̄)                                  (eq. 18, on log α)
///   θ̄_j ← (1 − τ)·θ̄_j + τ·θ_j
/// Only termination stops the bootstrap: a time-limit truncation is not stored as terminal.
/// The losses live in `SacLosses<Scalar>` so tests can check their gradients in double.
/// The twin critics' work (forward, backward, Adam, Polyak) runs as two tasks on the job's lanes
/// (exec/lanes.hpp); the same numbers come out on one lane or two.
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/json.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/settings.hpp"
#include "roel/core/suggest.hpp"
#include "roel/core/types.hpp"
#include "roel/exec/lanes.hpp"
#include "roel/io/atomic_file.hpp"
#include "roel/io/safetensors.hpp"
#include "roel/nn/adam.hpp"
#include "roel/nn/gemm.hpp"
#include "roel/nn/init.hpp"
#include "roel/nn/mlp.hpp"
#include "roel/nn/mlp_io.hpp"
#include "roel/nn/tanh_gaussian.hpp"
#include "roel/rl/replay_buffer.hpp"
#include "roel/rl/reward.hpp"

namespace roel::rl {

/// SAC's hyperparameters, defaults from the paper (appendix A.1) and the DADS reference.
struct SacConfig {
  std::vector<int> actor_hidden{512, 512};   ///< actor hidden widths (paper: 512, 512)
  std::vector<int> critic_hidden{512, 512};  ///< each critic's hidden widths
  double discount = 0.99;                    ///< γ
  double target_update_rate = 0.005;         ///< τ of the Polyak target update
  double actor_learning_rate = 3e-4;
  double critic_learning_rate = 3e-4;
  double alpha_learning_rate = 3e-4;
  int batch_size = 256;
  double alpha = 0.1;                        ///< the entropy temperature α, or its initial value when learned
  bool learn_alpha = false;                  ///< paper: fixed α = 0.1; true tunes log α against target_entropy
  std::optional<double> target_entropy;      ///< H̄; unset means −action_dim (SAC's heuristic)
  double reward_scale = 1.0;                 ///< DADS' agent_entropy 0.1 is a reward scale of 10
  nn::Init init = nn::Init::glorot_uniform;  ///< TF-Agents' Dense default
  /// The networks' products: fp32 (the paper's) or bf16 with fp32 accumulation (nn/gemm.hpp).
  nn::Precision precision = nn::Precision::fp32;

  /// Throws roel::Error::invalid naming the first field out of range.
  void validate() const {
    auto check_hidden = [](const char* key, const std::vector<int>& hidden) {
      for (int h : hidden)
        if (h <= 0) throw Error::invalid("SacConfig", key, h, "positive layer widths");
    };
    check_hidden("actor_hidden", actor_hidden);
    check_hidden("critic_hidden", critic_hidden);
    if (!(discount >= 0.0 && discount <= 1.0))
      throw Error::invalid("SacConfig", "discount", discount, "a value in [0, 1]");
    if (!(target_update_rate > 0.0 && target_update_rate <= 1.0))
      throw Error::invalid("SacConfig", "target_update_rate", target_update_rate, "a value in (0, 1]");
    for (auto [key, lr] : {std::pair{"actor_learning_rate", actor_learning_rate},
                           std::pair{"critic_learning_rate", critic_learning_rate},
                           std::pair{"alpha_learning_rate", alpha_learning_rate}})
      if (!(lr > 0.0 && std::isfinite(lr)))
        throw Error::invalid("SacConfig", key, lr, "a positive finite learning rate");
    if (batch_size <= 0) throw Error::invalid("SacConfig", "batch_size", batch_size, "a positive size");
    if (!(alpha > 0.0 && std::isfinite(alpha)))
      throw Error::invalid("SacConfig", "alpha", alpha, "a positive finite temperature");
    if (target_entropy && !std::isfinite(*target_entropy))
      throw Error::invalid("SacConfig", "target_entropy", *target_entropy, "a finite value");
    if (!(reward_scale > 0.0 && std::isfinite(reward_scale)))
      throw Error::invalid("SacConfig", "reward_scale", reward_scale, "a positive finite scale");
    nn::require_precision(precision, "SacConfig");
  }

  /// The settings as a table (core/settings.hpp): its JSON, and the keys a reader knows.
  template <class F>
  static void for_each_setting(F&& f) {
    f("actor_hidden", &SacConfig::actor_hidden, "actor hidden widths (paper: 512 512)");
    f("critic_hidden", &SacConfig::critic_hidden, "each critic's hidden widths");
    f("discount", &SacConfig::discount, "discount γ");
    f("target_update_rate", &SacConfig::target_update_rate, "τ of the Polyak target update");
    f("actor_learning_rate", &SacConfig::actor_learning_rate, "actor Adam learning rate");
    f("critic_learning_rate", &SacConfig::critic_learning_rate, "critics' Adam learning rate");
    f("alpha_learning_rate", &SacConfig::alpha_learning_rate, "Adam learning rate of log α");
    f("batch_size", &SacConfig::batch_size, "minibatch size");
    f("alpha", &SacConfig::alpha, "entropy temperature α, its initial value when learned");
    f("learn_alpha", &SacConfig::learn_alpha, "tune log α against target_entropy");
    f("target_entropy", &SacConfig::target_entropy, "target entropy H̄ (unset: −action_dim)");
    f("reward_scale", &SacConfig::reward_scale, "reward scale in the TD target");
    f("init", &SacConfig::init, "weight initialization: glorot_uniform, he_uniform or he_normal");
    f("precision", &SacConfig::precision, "the networks' products: fp32 or bf16 (fp32 accumulation)");
  }
  static constexpr const char* settings_name = "SacConfig";
  void validate(const std::string& where) const {
    try {
      validate();
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    }
  }

  nlohmann::json to_json() const { return settings_to_json(*this); }
  /// Reads the fields present in `j` over the defaults, then validates. `where` names the source.
  static SacConfig from_json(const nlohmann::json& j, const std::string& where) {
    return settings_from_json<SacConfig>(j, where);
  }
};

/// What one SAC update reports (means over the batch).
struct SacStatistics {
  float critic_loss = 0;  ///< L_Q, both critics summed
  float actor_loss = 0;   ///< L_π
  float alpha_loss = 0;   ///< L_α (0 when α is fixed)
  float alpha = 0;        ///< α used in this update
  float entropy = 0;      ///< −mean log π(ã|s, z), the policy entropy estimate
  float mean_q = 0;       ///< mean Q_1(s, z, a) on the batch actions
  float mean_target = 0;  ///< mean TD target y
  float mean_reward = 0;  ///< mean relabelled reward (before the reward scale)
  /// Empty when the update was applied; else what was not finite (the update then stopped
  /// before applying it, or part of it: the caller rolls back, see SacLearner::update).
  const char* fault = nullptr;

  bool finite() const noexcept {
    return fault == nullptr && std::isfinite(critic_loss) && std::isfinite(actor_loss) && std::isfinite(alpha_loss) &&
           std::isfinite(alpha) && std::isfinite(entropy) && std::isfinite(mean_q) && std::isfinite(mean_target) &&
           std::isfinite(mean_reward);
  }
};

/// SAC's three losses and their gradients over one batch, in any scalar type.
///
/// Holds every intermediate as a member so that repeated calls at one batch size allocate
/// nothing; one object serves one SAC (the calls share buffers: td_targets, critic_loss and
/// actor_loss in that order, as one update makes them).
/// @tparam Scalar float in training, double in the gradient-check tests.
template <class Scalar = float>
class SacLosses {
 public:
  using Net = nn::Mlp<Scalar>;
  using Mat = MatrixT<Scalar>;
  using Vec = VectorT<Scalar>;
  using RowVec = nn::RowVectorT<Scalar>;

  explicit SacLosses(int action_dim = 1) : head_(action_dim) {}

  int action_dim() const noexcept { return head_.action_dim(); }

  /// TD targets y = scale·r + γ·(1 − d)·(min_j Q̄_j(s', a') − α·log π(a'|s')), with
  /// a' = tanh(μ(s') + σ(s')·ε'). `next_policy_input` is [s'; z] (policy input × n),
  /// `next_noise` is ε' (action_dim × n), `rewards` and `terminated` have n entries.
  const RowVec& td_targets(const Net& actor, const Net& q1_target, const Net& q2_target,
                           const Eigen::Ref<const Mat>& next_policy_input, const Eigen::Ref<const Mat>& next_noise,
                           const Eigen::Ref<const Vec>& rewards, const Eigen::Ref<const Vec>& terminated,
                           Scalar discount, Scalar alpha, Scalar reward_scale) {
    const Eigen::Index n = next_policy_input.cols();
    if (rewards.size() != n || terminated.size() != n)
      throw Error("SacLosses::td_targets: rewards/terminated sizes differ from the batch");
    head_.forward(actor.forward(next_policy_input, actor_workspace_), next_noise);
    stack(next_policy_input, head_.actions(), critic_input_);
    // The twin critics are independent tasks (exec/lanes.hpp): two lanes run them at once.
    exec::for_each_task(2, [&](std::size_t j, std::size_t) {
      (j == 0 ? q1_target : q2_target).forward(critic_input_, j == 0 ? q1_workspace_ : q2_workspace_);
    });
    const Mat& q1 = q1_workspace_.activations.back();
    const Mat& q2 = q2_workspace_.activations.back();
    targets_ = (reward_scale * rewards.transpose().array() +
                discount * (Scalar(1) - terminated.transpose().array()) *
                    (q1.array().min(q2.array()) - alpha * head_.log_probabilities().array()))
                   .matrix();
    return targets_;
  }
  const RowVec& targets() const noexcept { return targets_; }

  /// L_Q = mean (Q1(x) − y)² + mean (Q2(x) − y)², x = [s; z; a]. Writes dL/dθ of each critic.
  Scalar critic_loss(const Net& q1, const Net& q2, const Eigen::Ref<const Mat>& critic_input,
                     const Eigen::Ref<const RowVec>& targets, Vec& q1_gradient, Vec& q2_gradient) {
    const Eigen::Index n = critic_input.cols();
    if (targets.cols() != n) throw Error("SacLosses::critic_loss: targets differ from the batch");
    const Scalar inv_n = Scalar(1) / Scalar(n);
    // Critic j's forward, error and backward: one task each, combined below in a fixed order.
    Scalar squared_error[2];
    exec::for_each_task(2, [&](std::size_t j, std::size_t) {
      const Net& q = j == 0 ? q1 : q2;
      auto& ws = j == 0 ? q1_workspace_ : q2_workspace_;
      RowVec& error = j == 0 ? output_gradient1_ : output_gradient2_;
      error = q.forward(critic_input, ws) - targets;
      squared_error[j] = error.squaredNorm();
      error *= Scalar(2) * inv_n;
      q.backward(error, ws, j == 0 ? &q1_gradient : &q2_gradient);
    });
    mean_q_ = q1_workspace_.activations.back().sum() * inv_n;
    return (squared_error[0] + squared_error[1]) * inv_n;
  }
  /// mean Q1 of the last critic_loss.
  Scalar mean_q() const noexcept { return mean_q_; }

  /// L_π = mean (α·log π(ã|s) − min_j Q_j(s, ã)), ã = tanh(μ(s) + σ(s)·ε). The critics are
  /// held fixed (only their input gradient is taken); writes dL/dθ of the actor.
  Scalar actor_loss(const Net& actor, const Net& q1, const Net& q2, const Eigen::Ref<const Mat>& policy_input,
                    const Eigen::Ref<const Mat>& noise, Scalar alpha, Vec& actor_gradient) {
    const Eigen::Index n = policy_input.cols();
    const int a_dim = action_dim();
    const Scalar inv_n = Scalar(1) / Scalar(n);
    head_.forward(actor.forward(policy_input, actor_workspace_), noise);
    stack(policy_input, head_.actions(), critic_input_);
    exec::for_each_task(2, [&](std::size_t j, std::size_t) {
      (j == 0 ? q1 : q2).forward(critic_input_, j == 0 ? q1_workspace_ : q2_workspace_);
    });
    const Mat& v1 = q1_workspace_.activations.back();
    const Mat& v2 = q2_workspace_.activations.back();
    // The gradient of min(Q1, Q2) goes to whichever critic is the smaller.
    first_is_min_ = (v1.array() <= v2.array()).template cast<Scalar>().matrix();
    const Scalar loss = (alpha * head_.log_probabilities().array() - v1.array().min(v2.array())).sum() * inv_n;
    output_gradient1_ = -inv_n * first_is_min_;
    output_gradient2_ = (first_is_min_.array() - Scalar(1)).matrix() * inv_n;
    // Back-propagate to the first layer's pre-activation only, then take dL/da from the
    // action columns of W₀: the full input gradient would also cover the observation and skill
    // rows, which nothing uses (44 of 48 rows at the paper's size).
    exec::for_each_task(2, [&](std::size_t j, std::size_t) {
      const Net& q = j == 0 ? q1 : q2;
      auto& ws = j == 0 ? q1_workspace_ : q2_workspace_;
      q.backward(j == 0 ? output_gradient1_ : output_gradient2_, ws, nullptr);
      action_gradients_[j].resize(a_dim, ws.deltas[0].cols());
      nn::gemm(q.precision(), q.weight(0).rightCols(a_dim).transpose(), ws.deltas[0], action_gradients_[j]);
    });
    action_gradient_ = action_gradients_[0] + action_gradients_[1];
    log_probability_gradient_.setConstant(n, alpha * inv_n);
    head_.backward(action_gradient_, log_probability_gradient_);
    actor.backward(head_.head_gradient(), actor_workspace_, &actor_gradient);
    return loss;
  }
  /// log π(ã|s) of the last actor_loss (what the α loss needs).
  const RowVec& actor_log_probabilities() const noexcept { return head_.log_probabilities(); }

  /// L_α = −mean log α·(log π + H̄); returns the loss and writes dL/d log α = −mean(log π + H̄).
  static Scalar alpha_loss(Scalar log_alpha, const Eigen::Ref<const RowVec>& log_probabilities, Scalar target_entropy,
                           Scalar& log_alpha_gradient) {
    const Scalar mean_excess = log_probabilities.array().mean() + target_entropy;
    log_alpha_gradient = -mean_excess;
    return -log_alpha * mean_excess;
  }

  /// The policy head of the last forward (actions, log-probabilities).
  const nn::TanhGaussian<Scalar>& head() const noexcept { return head_; }

 private:
  static void stack(const Eigen::Ref<const Mat>& top, const Mat& bottom, Mat& out) {
    out.resize(top.rows() + bottom.rows(), top.cols());
    out.topRows(top.rows()) = top;
    out.bottomRows(bottom.rows()) = bottom;
  }

  nn::TanhGaussian<Scalar> head_;
  typename Net::Workspace actor_workspace_, q1_workspace_, q2_workspace_;
  Mat critic_input_, action_gradient_, action_gradients_[2];
  RowVec targets_, output_gradient1_, output_gradient2_, first_is_min_, log_probability_gradient_;
  Scalar mean_q_ = 0;
};

/// Soft Actor-Critic over observations conditioned on a skill vector.
///
/// Policy input is [s; z] (observation then skill), critic input [s; z; a]. With skill_dim 0
/// this is plain SAC. All batch math is one GEMM per layer; every buffer is a member, so after
/// the first update at a batch size no update allocates (beyond Eigen's GEMM blocking).
/// @tparam R the reward policy (a model of `Reward`): relabels each batch before the update.
template <Reward R = ExtrinsicReward>
class Sac {
 public:
  using RewardType = R;

  /// Networks initialized from `rng`; the update noise stream is derived from it as well.
  Sac(int observation_dim, int skill_dim, int action_dim, SacConfig config, Rng& rng, R reward = R{})
      : config_(std::move(config)),
        observation_dim_(observation_dim),
        skill_dim_(skill_dim),
        action_dim_(action_dim),
        reward_(std::move(reward)),
        losses_(action_dim > 0 ? action_dim : 1),
        head_(action_dim > 0 ? action_dim : 1) {
    if (observation_dim <= 0) throw Error::invalid("Sac", "observation_dim", observation_dim, "a positive size");
    if (skill_dim < 0) throw Error::invalid("Sac", "skill_dim", skill_dim, "0 or more");
    if (action_dim <= 0) throw Error::invalid("Sac", "action_dim", action_dim, "a positive size");
    config_.validate();
    const int policy_in = observation_dim + skill_dim;
    actor_ = nn::Mlp<float>({policy_in, config_.actor_hidden, 2 * action_dim}, config_.init, rng);
    const nn::MlpShape critic_shape{policy_in + action_dim, config_.critic_hidden, 1};
    critic1_ = nn::Mlp<float>(critic_shape, config_.init, rng);
    critic2_ = nn::Mlp<float>(critic_shape, config_.init, rng);
    for (nn::Mlp<float>* net : {&actor_, &critic1_, &critic2_}) net->set_precision(config_.precision, "SacConfig");
    target_critic1_ = critic1_;
    target_critic2_ = critic2_;
    actor_optimizer_ = nn::Adam<float>(actor_.parameter_count(), {config_.actor_learning_rate});
    critic1_optimizer_ = nn::Adam<float>(critic1_.parameter_count(), {config_.critic_learning_rate});
    critic2_optimizer_ = nn::Adam<float>(critic2_.parameter_count(), {config_.critic_learning_rate});
    alpha_optimizer_ = nn::Adam<float>(1, {config_.alpha_learning_rate});
    log_alpha_ = Vector::Constant(1, static_cast<float>(std::log(config_.alpha)));
    log_alpha_gradient_ = Vector::Zero(1);
    noise_rng_ = Rng(mix64(rng.next() ^ static_cast<std::uint64_t>(Purpose::exploration)));
  }

  /// Frees what only updates use — batch-sized activations and inputs, parameter-sized
  /// gradients — for an agent that is only evaluated from now on (an archived pair); the next
  /// update makes them anew. Parameters, optimizer moments and α stay.
  void release_update_buffers() {
    losses_ = SacLosses<float>(losses_.action_dim());
    rewards_ = Vector();
    actor_gradient_ = Vector();
    critic1_gradient_ = Vector();
    critic2_gradient_ = Vector();
    policy_input_ = Matrix();
    next_policy_input_ = Matrix();
    critic_input_ = Matrix();
    noise_ = Matrix();
    next_noise_ = Matrix();
  }

  /// One full gradient step on `batch`: relabel rewards, critics, actor, α, targets.
  SacStatistics update(const TransitionBatch& batch) {
    check_batch(batch);
    const Eigen::Index n = batch.size();
    rewards_.resize(n);
    reward_.relabel(batch, rewards_);
    SacStatistics stats;
    // Each check stops the update before a non-finite number reaches the parameters.
    auto stop = [&stats](const char* fault) {
      stats.fault = fault;
      return stats;
    };
    if (!rewards_.allFinite()) return stop("relabelled reward");
    stack(batch.observations, batch.skills, policy_input_);
    stack(batch.next_observations, batch.skills, next_policy_input_);
    stack(policy_input_, batch.actions, critic_input_);
    noise_.resize(action_dim_, n);
    next_noise_.resize(action_dim_, n);
    nn::TanhGaussian<float>::draw_noise(noise_rng_, next_noise_);
    nn::TanhGaussian<float>::draw_noise(noise_rng_, noise_);

    const float alpha = this->alpha();
    stats.alpha = alpha;
    stats.mean_reward = rewards_.mean();
    const auto& targets = losses_.td_targets(actor_, target_critic1_, target_critic2_, next_policy_input_, next_noise_,
                                             rewards_, batch.terminated, static_cast<float>(config_.discount), alpha,
                                             static_cast<float>(config_.reward_scale));
    stats.mean_target = targets.mean();

    stats.critic_loss =
        losses_.critic_loss(critic1_, critic2_, critic_input_, targets, critic1_gradient_, critic2_gradient_);
    stats.mean_q = losses_.mean_q();
    if (!std::isfinite(stats.critic_loss)) return stop("critic loss");
    if (!critic1_gradient_.allFinite() || !critic2_gradient_.allFinite()) return stop("critic gradient");
    exec::for_each_task(2, [&](std::size_t j, std::size_t) {
      if (j == 0)
        critic1_optimizer_.step(critic1_.parameters(), critic1_gradient_);
      else
        critic2_optimizer_.step(critic2_.parameters(), critic2_gradient_);
    });

    // The actor sees the critics just updated, as in TF-Agents' train step.
    stats.actor_loss = losses_.actor_loss(actor_, critic1_, critic2_, policy_input_, noise_, alpha, actor_gradient_);
    if (!std::isfinite(stats.actor_loss)) return stop("actor loss");
    if (!actor_gradient_.allFinite()) return stop("actor gradient");
    actor_optimizer_.step(actor_.parameters(), actor_gradient_);
    const auto& log_probabilities = losses_.actor_log_probabilities();
    stats.entropy = -log_probabilities.mean();

    if (config_.learn_alpha) {
      stats.alpha_loss =
          SacLosses<float>::alpha_loss(log_alpha_[0], log_probabilities, target_entropy(), log_alpha_gradient_[0]);
      alpha_optimizer_.step(log_alpha_, log_alpha_gradient_);
    }

    const float tau = static_cast<float>(config_.target_update_rate);
    exec::for_each_task(2, [&](std::size_t j, std::size_t) {
      if (j == 0)
        nn::soft_update(target_critic1_, critic1_, tau);
      else
        nn::soft_update(target_critic2_, critic2_, tau);
    });
    ++updates_;
    return stats;
  }

  /// Actions for a batch of observations (observation_dim × n) and skills (skill_dim × n):
  /// a ~ π(·|s, z), or tanh(μ(s, z)) when `deterministic`. Noise comes from `rng`. The result
  /// (action_dim × n) stays valid until the next call.
  const Matrix& act(ConstMatrixRef observations, ConstMatrixRef skills, Rng& rng, bool deterministic = false) {
    const Eigen::Index n = observations.cols();
    if (observations.rows() != observation_dim_ || skills.rows() != skill_dim_ || skills.cols() != n)
      throw Error("Sac::act: observations " + std::to_string(observations.rows()) + "x" + std::to_string(n) +
                  " and skills " + std::to_string(skills.rows()) + "x" + std::to_string(skills.cols()) +
                  " do not match observation_dim " + std::to_string(observation_dim_) + " and skill_dim " +
                  std::to_string(skill_dim_));
    stack(observations, skills, act_input_);
    act_noise_.resize(action_dim_, n);
    if (deterministic)
      act_noise_.setZero();
    else
      nn::TanhGaussian<float>::draw_noise(rng, act_noise_);
    head_.forward(actor_.forward(act_input_, act_workspace_), act_noise_);
    return head_.actions();
  }

  /// The current α (exp of the learned log α, or the fixed value).
  float alpha() const noexcept { return std::exp(log_alpha_[0]); }
  /// H̄: the configured target entropy, or −action_dim.
  float target_entropy() const noexcept {
    return static_cast<float>(config_.target_entropy.value_or(-static_cast<double>(action_dim_)));
  }

  const SacConfig& config() const noexcept { return config_; }
  int observation_dim() const noexcept { return observation_dim_; }
  int skill_dim() const noexcept { return skill_dim_; }
  int action_dim() const noexcept { return action_dim_; }
  std::int64_t updates() const noexcept { return updates_; }
  R& reward() noexcept { return reward_; }
  const R& reward() const noexcept { return reward_; }
  const nn::Mlp<float>& actor() const noexcept { return actor_; }
  const nn::Mlp<float>& critic1() const noexcept { return critic1_; }
  const nn::Mlp<float>& critic2() const noexcept { return critic2_; }
  const nn::Mlp<float>& target_critic1() const noexcept { return target_critic1_; }
  const nn::Mlp<float>& target_critic2() const noexcept { return target_critic2_; }
  nn::Mlp<float>& actor() noexcept { return actor_; }

  /// Everything an update changes, to roll back to after a numerical fault.
  struct TrainingState {
    Vector actor, critic1, critic2, target_critic1, target_critic2;
    nn::Adam<float> actor_optimizer, critic1_optimizer, critic2_optimizer, alpha_optimizer;
    float log_alpha = 0;
    std::int64_t updates = 0;
  };
  void save_training_state(TrainingState& s) const {
    s.actor = actor_.parameters();
    s.critic1 = critic1_.parameters();
    s.critic2 = critic2_.parameters();
    s.target_critic1 = target_critic1_.parameters();
    s.target_critic2 = target_critic2_.parameters();
    s.actor_optimizer = actor_optimizer_;
    s.critic1_optimizer = critic1_optimizer_;
    s.critic2_optimizer = critic2_optimizer_;
    s.alpha_optimizer = alpha_optimizer_;
    s.log_alpha = log_alpha_[0];
    s.updates = updates_;
  }
  /// Restores a saved state; the noise stream is not rewound, so the next updates draw anew.
  void restore_training_state(const TrainingState& s) {
    actor_.parameters() = s.actor;
    critic1_.parameters() = s.critic1;
    critic2_.parameters() = s.critic2;
    target_critic1_.parameters() = s.target_critic1;
    target_critic2_.parameters() = s.target_critic2;
    actor_optimizer_ = s.actor_optimizer;
    critic1_optimizer_ = s.critic1_optimizer;
    critic2_optimizer_ = s.critic2_optimizer;
    alpha_optimizer_ = s.alpha_optimizer;
    log_alpha_[0] = s.log_alpha;
    updates_ = s.updates;
  }
  /// True when every parameter, optimizer moment and log α is finite (one pass over each vector).
  bool finite() const {
    for (const nn::Mlp<float>* net : {&actor_, &critic1_, &critic2_, &target_critic1_, &target_critic2_})
      if (!net->parameters().allFinite()) return false;
    for (const nn::Adam<float>* opt : {&actor_optimizer_, &critic1_optimizer_, &critic2_optimizer_})
      if (!opt->first_moment().allFinite() || !opt->second_moment().allFinite()) return false;
    return std::isfinite(log_alpha_[0]) && std::isfinite(alpha_optimizer_.first_moment()[0]) &&
           std::isfinite(alpha_optimizer_.second_moment()[0]);
  }

  /// Forgets optimizer moments (POET resets optimizers when a pair adopts a transfer).
  void reset_optimizers() {
    actor_optimizer_.reset();
    critic1_optimizer_.reset();
    critic2_optimizer_.reset();
    alpha_optimizer_.reset();
  }

  /// Appends the complete SAC state to `file` under names starting with `prefix` (networks as
  /// PyTorch nn.Linear stacks `<prefix>.actor.0.weight`, Adam moments, and a JSON state —
  /// sizes, config, α, step counters, noise stream — in the metadata key `<prefix>.sac`).
  void save(io::TensorFile& file, const std::string& prefix) const {
    const std::string p = prefix.empty() ? "" : prefix + ".";
    for (const auto& [name, net] : networks()) nn::append_tensors(file, *net, p + name);
    for (const auto& [name, opt] : optimizers()) {
      append_vector(file, p + "adam." + name + ".first_moment", opt->first_moment());
      append_vector(file, p + "adam." + name + ".second_moment", opt->second_moment());
    }
    nlohmann::json state = {{"format", "roel.sac"},
                            {"version", 1},
                            {"observation_dim", observation_dim_},
                            {"skill_dim", skill_dim_},
                            {"action_dim", action_dim_},
                            {"config", config_.to_json()},
                            {"log_alpha", log_alpha_[0]},
                            {"alpha_first_moment", alpha_optimizer_.first_moment()[0]},
                            {"alpha_second_moment", alpha_optimizer_.second_moment()[0]},
                            {"updates", updates_}};
    for (const auto& [name, opt] : optimizers()) state["adam_steps"][name] = opt->steps();
    state["adam_steps"]["alpha"] = alpha_optimizer_.steps();
    state["noise_rng"] = to_json(noise_rng_.state());
    file.metadata[p + "sac"] = state.dump();
  }

  /// Restores what `save(file, prefix)` wrote into this SAC, which must have the same sizes and
  /// network shapes (the hyperparameters of this object are kept). `where` names the source in
  /// errors. A bad file leaves this SAC unchanged.
  void load(const io::TensorFile& file, const std::string& prefix, const std::string& where = "SAC state") {
    const std::string p = prefix.empty() ? "" : prefix + ".";
    const auto meta = file.metadata.find(p + "sac");
    if (meta == file.metadata.end()) throw Error(where + ": no SAC state under '" + p + "sac'");
    nlohmann::json state;
    try {
      state = parse_json(meta->second, where);
    } catch (const nlohmann::json::exception& e) {
      throw Error(where + ": SAC state is not valid JSON: " + e.what());
    }
    try {
      if (state.value("format", "") != "roel.sac")
        throw Error::invalid(where, "format", state.value("format", ""), "\"roel.sac\"");
      using SizeField = std::pair<const char*, int>;
      for (const SizeField& field : {SizeField{"observation_dim", observation_dim_}, SizeField{"skill_dim", skill_dim_},
                                     SizeField{"action_dim", action_dim_}})
        if (const int found = SettingCodec<int>::from_json(state.at(field.first), where, field.first);
            found != field.second)
          throw Error::invalid(where, field.first, found, std::to_string(field.second) + " (this SAC's size)");
      // Load into copies first so a bad file leaves this SAC unchanged.
      auto nets = networks_mutable();
      auto opts = optimizers_mutable();
      std::vector<nn::Mlp<float>> net_copies;
      std::vector<nn::Adam<float>> opt_copies;
      for (const auto& [name, net] : nets) {
        net_copies.push_back(*net);
        nn::load_tensors(net_copies.back(), file, p + name, where);
      }
      for (const auto& [name_, opt] : opts) {
        const std::string& name = name_;
        opt_copies.push_back(*opt);
        load_vector(file, p + "adam." + name + ".first_moment", opt_copies.back().first_moment(), where);
        load_vector(file, p + "adam." + name + ".second_moment", opt_copies.back().second_moment(), where);
        // Adam divides by the root of the second moment: a negative one is NaN at the next update.
        if (!(opt_copies.back().second_moment().array() >= 0.0f).all())
          throw Error::invalid(where, p + "adam." + name + ".second_moment", "(a negative entry)",
                               "non-negative second moments");
        opt_copies.back().set_steps(count(state.at("adam_steps").at(name), where, "adam_steps." + name));
      }
      nn::Adam<float> alpha_optimizer = alpha_optimizer_;
      alpha_optimizer.first_moment()[0] = real(state.at("alpha_first_moment"), where, "alpha_first_moment");
      alpha_optimizer.second_moment()[0] = real(state.at("alpha_second_moment"), where, "alpha_second_moment");
      if (!(alpha_optimizer.second_moment()[0] >= 0.0f))
        throw Error::invalid(where, "alpha_second_moment", alpha_optimizer.second_moment()[0], "a non-negative number");
      alpha_optimizer.set_steps(count(state.at("adam_steps").at("alpha"), where, "adam_steps.alpha"));
      const float log_alpha = real(state.at("log_alpha"), where, "log_alpha");
      const std::int64_t updates = count(state.at("updates"), where, "updates");
      const Rng::State rs = rng_state_from_json(state.at("noise_rng"), where);
      // Everything parsed: commit.
      for (std::size_t i = 0; i < nets.size(); ++i) *nets[i].second = std::move(net_copies[i]);
      for (std::size_t i = 0; i < opts.size(); ++i) *opts[i].second = std::move(opt_copies[i]);
      alpha_optimizer_ = std::move(alpha_optimizer);
      log_alpha_[0] = log_alpha;
      updates_ = updates;
      noise_rng_.set_state(rs);
    } catch (const nlohmann::json::exception& e) {
      throw Error(where + ": missing or mistyped SAC state field: " + e.what());
    }
  }

  /// Writes `directory`/sac.safetensors atomically: `save(file, "")` as one file that opens in
  /// Python (the JSON state is its metadata entry "sac").
  void save(const std::filesystem::path& directory) const {
    std::filesystem::create_directories(directory);
    io::TensorFile file;
    file.metadata["format"] = "roel.sac";
    save(file, "");
    io::save_safetensors(directory / "sac.safetensors", file);
  }

  /// Restores what `save(directory)` wrote. Throws roel::Error naming the file.
  void load(const std::filesystem::path& directory) {
    const auto path = directory / "sac.safetensors";
    load(io::load_safetensors(path), "", path.string());
  }

  /// The deterministic action tanh(μ(s, z)) for a batch, with caller-owned buffers: safe to
  /// call concurrently on one SAC (POET scores one agent in many environments at once).
  void act_deterministic(ConstMatrixRef observations, ConstMatrixRef skills, nn::Mlp<float>::Workspace& ws,
                         Matrix& input, Matrix& actions) const {
    if (observations.rows() != observation_dim_ || skills.rows() != skill_dim_ || skills.cols() != observations.cols())
      throw Error("Sac::act_deterministic: observation/skill sizes do not match this SAC");
    stack(observations, skills, input);
    const Matrix& out = actor_.forward(input, ws);
    actions.resize(action_dim_, out.cols());
    actions = out.topRows(action_dim_).array().tanh().matrix();
  }

 private:
  void check_batch(const TransitionBatch& batch) const {
    if (batch.observation_dim() != observation_dim_ || batch.skill_dim() != skill_dim_ ||
        batch.action_dim() != action_dim_ || batch.size() <= 0)
      throw Error("Sac::update: batch widths (observation " + std::to_string(batch.observation_dim()) + ", skill " +
                  std::to_string(batch.skill_dim()) + ", action " + std::to_string(batch.action_dim()) + ", size " +
                  std::to_string(batch.size()) + ") do not match this SAC");
  }
  static void stack(const Eigen::Ref<const Matrix>& top, const Eigen::Ref<const Matrix>& bottom, Matrix& out) {
    out.resize(top.rows() + bottom.rows(), top.cols());
    out.topRows(top.rows()) = top;
    out.bottomRows(bottom.rows()) = bottom;
  }
  static void append_vector(io::TensorFile& file, const std::string& name, const Vector& v) {
    file.tensors.push_back({name, {v.size()}, std::vector<float>(v.data(), v.data() + v.size())});
  }
  /// A count in the SAC state: a non-negative integer. get<std::int64_t> would take −1 (a
  /// negative Adam step count divides by 1 − β^0 = 0 next step) and 1e20 (undefined behaviour).
  static std::int64_t count(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_number_unsigned() ||
        v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      throw Error::invalid(where, key, v.dump(), "a non-negative integer");
    return v.get<std::int64_t>();
  }
  /// A float in the SAC state: get<float> of a number beyond float's range is undefined behaviour.
  static float real(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_number() || !(std::abs(v.get<double>()) <= std::numeric_limits<float>::max()))
      throw Error::invalid(where, key, v.dump(), "a finite float");
    return static_cast<float>(v.get<double>());
  }
  static void load_vector(const io::TensorFile& file, const std::string& name, Vector& v, const std::string& where) {
    const io::Tensor* t = file.find(name);
    if (t == nullptr) throw Error(where + ": tensor '" + name + "' is missing");
    if (t->shape != std::vector<std::int64_t>{v.size()})
      throw Error::invalid(where, name, t->element_count(), std::to_string(v.size()) + " values");
    v = Eigen::Map<const Vector>(t->data.data(), v.size());
  }
  std::vector<std::pair<std::string, const nn::Mlp<float>*>> networks() const {
    return {{"actor", &actor_},
            {"critic1", &critic1_},
            {"critic2", &critic2_},
            {"target_critic1", &target_critic1_},
            {"target_critic2", &target_critic2_}};
  }
  std::vector<std::pair<std::string, nn::Mlp<float>*>> networks_mutable() {
    return {{"actor", &actor_},
            {"critic1", &critic1_},
            {"critic2", &critic2_},
            {"target_critic1", &target_critic1_},
            {"target_critic2", &target_critic2_}};
  }
  std::vector<std::pair<std::string, const nn::Adam<float>*>> optimizers() const {
    return {{"actor", &actor_optimizer_}, {"critic1", &critic1_optimizer_}, {"critic2", &critic2_optimizer_}};
  }
  std::vector<std::pair<std::string, nn::Adam<float>*>> optimizers_mutable() {
    return {{"actor", &actor_optimizer_}, {"critic1", &critic1_optimizer_}, {"critic2", &critic2_optimizer_}};
  }

  SacConfig config_;
  int observation_dim_, skill_dim_, action_dim_;
  R reward_;
  nn::Mlp<float> actor_, critic1_, critic2_, target_critic1_, target_critic2_;
  nn::Adam<float> actor_optimizer_, critic1_optimizer_, critic2_optimizer_, alpha_optimizer_;
  Vector log_alpha_, log_alpha_gradient_;
  Rng noise_rng_;
  std::int64_t updates_ = 0;

  SacLosses<float> losses_;
  Vector rewards_, actor_gradient_, critic1_gradient_, critic2_gradient_;
  Matrix policy_input_, next_policy_input_, critic_input_, noise_, next_noise_;
  // act() has its own buffers so acting between updates does not disturb them.
  nn::TanhGaussian<float> head_;
  nn::Mlp<float>::Workspace act_workspace_;
  Matrix act_input_, act_noise_;
};

}  // namespace roel::rl
