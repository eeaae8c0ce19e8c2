#pragma once
/// The DADS intrinsic reward (paper §3.2, eq. 3) — the hottest code in roel: every SAC batch is
/// relabelled with it from the current skill dynamics.
///
/// Paper, eq. 3:   r_z(s, a, s') = log( q_φ(s'|s,z) / Σ_{i=1..L} q_φ(s'|s,z_i) ) + log L.
/// As computed (the DADS reference, whose choice we follow; the paper's form with the true skill
/// among the L + 1 terms of the denominator):
///   r = log(L + 1) − log(1 + Σ_{i=1..L} exp(clip(ℓ_i − ℓ, −50, 50))),
///   ℓ = log q_φ(Δs | s, z), ℓ_i = log q_φ(Δs | s, z_i),
/// which is bounded, r ≤ log(L + 1), and ≥ about −50 thanks to the clip. The alternatives z_i
/// are drawn from the prior for every transition, or — for a discrete prior — all D − 1 other
/// skills are enumerated (the exact marginal, L = D − 1).
///
/// How it is fast (see docs/benchmarks.md, "DADS reward kernel"):
/// - No tiling. The first layer splits as W₀·[s; z] = W_s·s + W_z·z: W_s·s (+ b₀) is computed
///   once per transition; for one-hot skills W_z·e_k is column k of W_z, a broadcast add; for
///   continuous skills W_z·z_i is a thin GEMM (skill_dim deep).
/// - Columns are processed in chunks of a few alternatives × the transitions, so that each layer
///   is one large GEMM whose output stays in cache for the next layer and the density.
/// - The mixture log-sum-exp runs on each chunk while it is in cache, writing one ℓ per
///   (transition, alternative); the log-sum-exp over alternatives then runs over that small
///   B × (L + 1) table. For one-hot skills ℓ of the true skill is read with the skills as a mask.
/// - The chunks of a transition block are independent tasks on the job's lanes
///   (exec/lanes.hpp): the chunking depends only on the sizes, never on the lane count, so the
///   rewards are the same bits on any number of lanes.
/// - Every buffer lives in a `DadsRewardWorkspace`, sized on the first call.
/// - Every product goes through nn::gemm in the dynamics network's precision (fp32, or bf16
///   factors with fp32 accumulation); the density and the log-sum-exps stay fp32.
#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/dads/skill_dynamics.hpp"
#include "roel/dads/skill_prior.hpp"
#include "roel/exec/lanes.hpp"
#include "roel/nn/activation.hpp"
#include "roel/nn/gemm.hpp"
#include "roel/rl/reward.hpp"

namespace roel::dads {

/// Buffers of the reward kernel. Reusing one at a fixed batch size and alternative count
/// allocates no roel buffer (Eigen's own GEMM may still allocate its packing blocks; with
/// ROEL_USE_BLAS, OpenBLAS uses its preallocated pool).
template <class Scalar = float>
struct DadsRewardWorkspace {
  using Mat = MatrixT<Scalar>;
  using Vec = VectorT<Scalar>;

  /// Columns per GEMM chunk (rounded to whole alternatives × transition block). 512 keeps a
  /// 512-wide activation chunk (1 MB) in L2/L3 between layers while the GEMM runs at speed, and
  /// cuts the paper's 256 × 20 table into 10 chunks, which 2 or 5 lanes share evenly (measured:
  /// 1% slower than 1024 on one lane, 17% faster on two; docs/benchmarks.md).
  Eigen::Index chunk_columns = 512;

  /// What one chunk needs while it runs: one per lane, so lanes run chunks side by side.
  struct Lane {
    std::vector<Mat> layers;  ///< per layer: output of a chunk, width_l × chunk capacity
    typename nn::MixtureGaussianHead<Scalar>::Scratch mixture;
  };

  Mat states;      ///< normalized s, input_width × B
  Mat targets;     ///< normalized Δs, target_width × B
  Mat state_part;  ///< W_s·s + b₀ of a transition block, H₀ × b
  std::vector<Lane> lanes;
  Mat log_probs;       ///< ℓ table, B × (alternatives + 1)
  Vec true_log_probs;  ///< ℓ of the skill that generated each transition (one-hot path)
  Mat alternatives;    ///< alternatives drawn from a prior, skill_dim × (L·B)
};

namespace detail {

/// Writes ℓ(transition i, alternative a) into ws.log_probs(i, a) for `count` alternatives.
/// `skill_part(a, t0, b, h, activation)` sets h (H₀ × b) to the first layer's pre-activation
/// of alternative a for transitions [t0, t0 + b): ws.state_part (W_s·s + b₀) plus W_z·z_a; it
/// returns true when it has also applied `activation` (fused into the same pass).
template <class Scalar, class SkillPart>
void log_prob_table(const SkillDynamics<Scalar>& dynamics, Eigen::Index transitions, Eigen::Index count,
                    DadsRewardWorkspace<Scalar>& ws, SkillPart&& skill_part) {
  using Mat = MatrixT<Scalar>;
  const auto& net = dynamics.network();
  const auto& head = dynamics.head();
  const int L = net.layer_count();
  const Eigen::Index capacity = std::max<Eigen::Index>(ws.chunk_columns, 1);
  const Eigen::Index block = std::min(transitions, capacity);              // transitions per chunk
  const Eigen::Index group = std::max<Eigen::Index>(1, capacity / block);  // alternatives per chunk
  const Eigen::Index columns = block * std::min(group, count);

  const std::size_t lanes = exec::lane_count();
  if (ws.lanes.size() < lanes) ws.lanes.resize(lanes);
  for (std::size_t k = 0; k < lanes; ++k) {
    auto& layers = ws.lanes[k].layers;
    layers.resize(static_cast<std::size_t>(L));
    for (int l = 0; l < L; ++l) {
      Mat& m = layers[static_cast<std::size_t>(l)];
      if (m.rows() != net.weight(l).rows() || m.cols() < columns) m.resize(net.weight(l).rows(), columns);
    }
  }
  if (ws.log_probs.rows() != transitions || ws.log_probs.cols() != count) ws.log_probs.resize(transitions, count);

  const int w = dynamics.input_width();
  const auto w0 = net.weight(0);
  const auto w_state = w0.leftCols(w);
  const nn::Activation first = net.activation_of(0);

  for (Eigen::Index t0 = 0; t0 < transitions; t0 += block) {
    const Eigen::Index b = std::min(block, transitions - t0);
    if (ws.state_part.rows() != w0.rows() || ws.state_part.cols() < block) ws.state_part.resize(w0.rows(), block);
    auto state_part = ws.state_part.leftCols(b);
    state_part.colwise() = net.bias(0);
    nn::gemm(net.precision(), w_state, ws.states.middleCols(t0, b), state_part, true);
    // Chunk c covers alternatives [c·group, c·group + na) of this block: one task each.
    const Eigen::Index chunks = (count + group - 1) / group;
    exec::for_each_task(static_cast<std::size_t>(chunks), [&](std::size_t chunk, std::size_t lane) {
      auto& layers = ws.lanes[lane].layers;
      const Eigen::Index a0 = static_cast<Eigen::Index>(chunk) * group;
      const Eigen::Index na = std::min(group, count - a0);
      const Eigen::Index m = na * b;
      // Layer 0: the state part once per transition, plus each alternative's skill part.
      for (Eigen::Index j = 0; j < na; ++j) {
        auto h = layers[0].middleCols(j * b, b);
        if (!skill_part(a0 + j, t0, b, h, first)) nn::activate(first, h);
      }
      // Hidden and output layers: one GEMM each over the whole chunk.
      for (int l = 1; l < L; ++l) {
        const auto in = layers[static_cast<std::size_t>(l - 1)].leftCols(m);
        auto out = layers[static_cast<std::size_t>(l)].leftCols(m);
        // Bias first, then C += W·X: Eigen's `C = W·X` would zero C before the same GEMM,
        // one more pass over the chunk.
        out.colwise() = net.bias(l);
        nn::gemm(net.precision(), net.weight(l), in, out, true);
        if (net.activation_of(l) == nn::Activation::relu)
          out = out.cwiseMax(Scalar(0));
        else
          nn::activate(net.activation_of(l), out);
      }
      // The mixture log-density of each alternative's block while the chunk is in cache.
      const Mat& outputs = layers[static_cast<std::size_t>(L - 1)];
      for (Eigen::Index j = 0; j < na; ++j)
        head.log_prob(outputs.middleCols(j * b, b), ws.targets.middleCols(t0, b),
                      ws.log_probs.col(a0 + j).segment(t0, b), ws.lanes[lane].mixture);
    });
  }
}

template <class Scalar>
void check_batch(const SkillDynamics<Scalar>& dynamics, Eigen::Index obs_cols, Eigen::Index next_cols,
                 Eigen::Index skill_rows, Eigen::Index skill_cols, Eigen::Index reward_size) {
  if (next_cols != obs_cols || skill_cols != obs_cols || reward_size != obs_cols)
    throw Error::invalid(
        "dads_reward", "batch columns",
        std::to_string(next_cols) + "/" + std::to_string(skill_cols) + "/" + std::to_string(reward_size),
        std::to_string(obs_cols) +
            " (observations' columns) for next "
            "observations, skills and rewards");
  if (skill_rows != dynamics.skill_dim())
    throw Error::invalid("dads_reward", "skills rows", skill_rows,
                         std::to_string(dynamics.skill_dim()) + " (the dynamics' skill_dim)");
}

}  // namespace detail

/// Eq. 3 with all D one-hot skills enumerated (L = D − 1, the exact marginal of a discrete
/// uniform prior): `skills` (D × B) must be one-hot. `rewards` (B) receives
/// r = log D − log Σ_k exp(clip(ℓ_k − ℓ, −50, 50)) over all k, which is the reference's
/// log(L+1) − log(1 + Σ_{k ≠ z} …) since the true skill's term is exp(0) = 1.
template <class Scalar>
void dads_reward(const SkillDynamics<Scalar>& dynamics,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& observations,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& next_observations,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& skills,
                 std::type_identity_t<Eigen::Ref<VectorT<Scalar>>> rewards, DadsRewardWorkspace<Scalar>& ws) {
  const Eigen::Index B = observations.cols();
  detail::check_batch(dynamics, B, next_observations.cols(), skills.rows(), skills.cols(), rewards.size());
  const Eigen::Index D = dynamics.skill_dim();
  if (D < 2) throw Error::invalid("dads_reward", "skill_dim", D, "at least 2 one-hot skills");
  const bool one_hot = ((skills.array() == Scalar(0)) || (skills.array() == Scalar(1))).all() &&
                       (skills.colwise().sum().array() == Scalar(1)).all();
  if (!one_hot)
    throw Error(
        "dads_reward: enumerating skills needs one-hot skills (columns of 0s and one 1); "
        "pass sampled alternatives for continuous skills");
  if (B == 0) return;
  dynamics.normalized_states(observations, ws.states);
  dynamics.normalized_targets(observations, next_observations, ws.targets);
  const auto w_skill = dynamics.network().weight(0).rightCols(D);
  detail::log_prob_table(dynamics, B, D, ws,
                         [&](Eigen::Index a, Eigen::Index, Eigen::Index b, auto& h, nn::Activation activation) {
                           // One pass: state part + skill a's column of W_z, then ReLU.
                           if (activation == nn::Activation::relu) {
                             h = (ws.state_part.leftCols(b).colwise() + w_skill.col(a)).cwiseMax(Scalar(0));
                             return true;
                           }
                           h = ws.state_part.leftCols(b).colwise() + w_skill.col(a);
                           return false;
                         });
  // ℓ of the true skill: the one-hot skills are the mask.
  ws.true_log_probs.resize(B);
  ws.true_log_probs.noalias() = (ws.log_probs.array() * skills.transpose().array()).rowwise().sum().matrix();
  const Scalar log_count = Scalar(std::log(static_cast<double>(D)));
  rewards.noalias() = (log_count - (ws.log_probs.colwise() - ws.true_log_probs)
                                       .array()
                                       .max(Scalar(-50))
                                       .min(Scalar(50))
                                       .exp()
                                       .rowwise()
                                       .sum()
                                       .log())
                          .matrix();
}

/// Eq. 3 with given alternatives: `alternatives` (skill_dim × L·B), column l·B + i is the l-th
/// alternative skill of transition i (drawn from the prior; any skills, one-hot or continuous).
template <class Scalar>
void dads_reward(const SkillDynamics<Scalar>& dynamics,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& observations,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& next_observations,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& skills,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& alternatives,
                 std::type_identity_t<Eigen::Ref<VectorT<Scalar>>> rewards, DadsRewardWorkspace<Scalar>& ws) {
  const Eigen::Index B = observations.cols();
  detail::check_batch(dynamics, B, next_observations.cols(), skills.rows(), skills.cols(), rewards.size());
  if (B == 0) return;
  if (alternatives.rows() != dynamics.skill_dim() || alternatives.cols() % B != 0 || alternatives.cols() == 0)
    throw Error::invalid("dads_reward", "alternatives shape",
                         std::to_string(alternatives.rows()) + "x" + std::to_string(alternatives.cols()),
                         "skill_dim × (L·B) with L ≥ 1 alternatives per transition");
  const Eigen::Index L = alternatives.cols() / B;
  dynamics.normalized_states(observations, ws.states);
  dynamics.normalized_targets(observations, next_observations, ws.targets);
  const auto w_skill = dynamics.network().weight(0).rightCols(dynamics.skill_dim());
  // Alternative 0 is the true skill, 1..L the sampled ones.
  detail::log_prob_table(dynamics, B, L + 1, ws,
                         [&](Eigen::Index a, Eigen::Index t0, Eigen::Index b, auto& h, nn::Activation) {
                           h = ws.state_part.leftCols(b);
                           const auto precision = dynamics.network().precision();
                           if (a == 0)
                             nn::gemm(precision, w_skill, skills.middleCols(t0, b), h, true);
                           else
                             nn::gemm(precision, w_skill, alternatives.middleCols((a - 1) * B + t0, b), h, true);
                           return false;
                         });
  const Scalar log_count = Scalar(std::log(static_cast<double>(L + 1)));
  rewards.noalias() = (log_count - (Scalar(1) + (ws.log_probs.rightCols(L).colwise() - ws.log_probs.col(0))
                                                    .array()
                                                    .max(Scalar(-50))
                                                    .min(Scalar(50))
                                                    .exp()
                                                    .rowwise()
                                                    .sum())
                                       .log())
                          .matrix();
}

/// Eq. 3 with the alternatives from a prior: `alternative_count` = L fresh samples per
/// transition from `prior` (into ws.alternatives, from `rng`), or 0 to enumerate every skill
/// of an enumerable prior (the reference's default for discrete priors).
template <class Scalar, SkillPrior Prior>
void dads_reward(const SkillDynamics<Scalar>& dynamics, const Prior& prior,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& observations,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& next_observations,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& skills, int alternative_count, Rng& rng,
                 std::type_identity_t<Eigen::Ref<VectorT<Scalar>>> rewards, DadsRewardWorkspace<Scalar>& ws) {
  if (prior.skill_dim() != dynamics.skill_dim())
    throw Error::invalid("dads_reward", "prior skill_dim", prior.skill_dim(),
                         std::to_string(dynamics.skill_dim()) + " (the dynamics' skill_dim)");
  if (alternative_count == 0) {
    if constexpr (Prior::enumerable) {
      dads_reward(dynamics, observations, next_observations, skills, rewards, ws);
      return;
    } else {
      throw Error::invalid("dads_reward", "alternative_count", 0, "at least 1 for a prior that cannot be enumerated");
    }
  }
  if (alternative_count < 0)
    throw Error::invalid("dads_reward", "alternative_count", alternative_count,
                         "0 (enumerate) or a positive sample count");
  ws.alternatives.resize(dynamics.skill_dim(), Eigen::Index(alternative_count) * observations.cols());
  prior.sample(rng, ws.alternatives);
  dads_reward(dynamics, observations, next_observations, skills, ws.alternatives, rewards, ws);
}

/// The DADS intrinsic reward as SAC's reward policy (`rl::Reward`): relabels every sampled
/// batch with eq. 3 from the current skill dynamics, which it reads but does not own (the DADS
/// learner trains it between SAC updates).
/// @tparam Dynamics the skill dynamics (`SkillDynamics<float>`).
/// @tparam Prior the skill prior the alternatives come from (`SkillPrior`).
template <class Dynamics, SkillPrior Prior>
class DadsReward {
 public:
  /// `alternative_count` = L samples per transition, or 0 to enumerate every skill of an
  /// enumerable prior (the reference's default; paper: D = 20 one-hot skills). `rng` is the
  /// stream the alternatives are drawn from (unused when enumerating).
  DadsReward(const Dynamics& dynamics, Prior prior, int alternative_count, Rng rng)
      : dynamics_(&dynamics), prior_(std::move(prior)), alternative_count_(alternative_count), rng_(rng) {
    if (alternative_count < 0 || (alternative_count == 0 && !Prior::enumerable))
      throw Error::invalid(
          "DadsReward", "alternative_count", alternative_count,
          Prior::enumerable ? "0 (enumerate) or a positive sample count" : "a positive sample count (reference: 100)");
    if (prior_.skill_dim() != dynamics.skill_dim())
      throw Error::invalid("DadsReward", "prior skill_dim", prior_.skill_dim(),
                           std::to_string(dynamics.skill_dim()) + " (the dynamics' skill_dim)");
  }

  /// The rewards of `batch`: looked up by slot when `score_buffer` has scored the buffer the
  /// batch was sampled from, else computed from the current dynamics.
  void relabel(const rl::TransitionBatch& batch, Eigen::Ref<Vector> rewards) {
    if (buffer_scored_ && batch.slots.size() == batch.size()) {
      for (Eigen::Index j = 0; j < batch.slots.size(); ++j) rewards[j] = buffer_rewards_[batch.slots[j]];
      return;
    }
    dads_reward(*dynamics_, prior_, batch.observations, batch.next_observations, batch.skills, alternative_count_, rng_,
                rewards, workspace_);
  }

  /// Scores the first `size` slots of a replay buffer's storage once, so that the batches
  /// sampled from it until `forget_buffer_scores` are relabelled by lookup. Valid only while
  /// neither the dynamics nor the buffer change: the DADS learner calls it after the skill-
  /// dynamics steps and forgets after the SAC updates (the dynamics are frozen in between).
  /// With an enumerated prior the rewards are bit-identical to per-batch relabelling (each
  /// transition's reward depends on its own column only); with sampled alternatives each
  /// transition gets one draw per call instead of one per sampled batch.
  void score_buffer(const rl::TransitionBatch& storage, Eigen::Index size) {
    buffer_rewards_.resize(size);
    dads_reward(*dynamics_, prior_, storage.observations.leftCols(size), storage.next_observations.leftCols(size),
                storage.skills.leftCols(size), alternative_count_, rng_, buffer_rewards_, workspace_);
    buffer_scored_ = true;
  }
  void forget_buffer_scores() noexcept { buffer_scored_ = false; }
  /// Frees the kernel's buffers and the buffer scores (an archived agent, only ever evaluated
  /// again, would otherwise keep a workspace sized to score a whole replay buffer). The next
  /// relabel sizes them anew.
  void release_buffers() {
    workspace_ = DadsRewardWorkspace<float>{};
    buffer_rewards_ = Vector();
    buffer_scored_ = false;
  }

  /// Points the reward at another dynamics (after the learner holding both is copied).
  void rebind(const Dynamics& dynamics) noexcept { dynamics_ = &dynamics; }
  const Dynamics& dynamics() const noexcept { return *dynamics_; }
  const Prior& prior() const noexcept { return prior_; }
  int alternative_count() const noexcept { return alternative_count_; }
  Rng& rng() noexcept { return rng_; }
  /// The alternatives' stream, for checkpoints.
  const Rng& rng() const noexcept { return rng_; }

 private:
  const Dynamics* dynamics_;
  Prior prior_;
  int alternative_count_;
  Rng rng_;
  DadsRewardWorkspace<float> workspace_;
  Vector buffer_rewards_;  ///< by replay slot, while buffer_scored_
  bool buffer_scored_ = false;
};

/// The flop count the kernel must do for B transitions and `count` = L + 1 skill evaluations
/// each, with the first layer split (W_s·s once; W_z·z per evaluation unless one-hot).
template <class Scalar>
double dads_reward_flops(const SkillDynamics<Scalar>& dynamics, Eigen::Index transitions, Eigen::Index count,
                         bool one_hot) {
  const auto& net = dynamics.network();
  double flops = 2.0 * net.weight(0).rows() * dynamics.input_width() * transitions;
  if (!one_hot) flops += 2.0 * net.weight(0).rows() * dynamics.skill_dim() * transitions * count;
  for (int l = 1; l < net.layer_count(); ++l)
    flops += 2.0 * net.weight(l).rows() * net.weight(l).cols() * transitions * count;
  return flops;
}

namespace naive {

/// Eq. 3 the straightforward way, for tests and as the benchmark's baseline: inputs tiled
/// L + 1 times and run as one forward pass (as the reference does), then per-sample loops for
/// the mixture density and the reward. `alternatives` as for `dads_reward`, or null to
/// enumerate the other D − 1 one-hot skills by rolling (the reference's np.roll).
template <class Scalar>
void dads_reward(const SkillDynamics<Scalar>& dynamics,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& observations,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& next_observations,
                 const std::type_identity_t<Eigen::Ref<const MatrixT<Scalar>>>& skills,
                 const std::type_identity_t<MatrixT<Scalar>>* alternatives,
                 std::type_identity_t<Eigen::Ref<VectorT<Scalar>>> rewards) {
  using Mat = MatrixT<Scalar>;
  const Eigen::Index B = observations.cols();
  const int D = dynamics.skill_dim();
  Mat alt;
  if (alternatives == nullptr) {
    alt = Mat::Zero(D, Eigen::Index(D - 1) * B);
    for (int r = 1; r < D; ++r)
      for (Eigen::Index i = 0; i < B; ++i) {
        Eigen::Index k = 0;
        skills.col(i).maxCoeff(&k);
        alt((k + r) % D, (r - 1) * B + i) = Scalar(1);
      }
  } else {
    alt = *alternatives;
  }
  const Eigen::Index L = alt.cols() / B;
  Mat states, targets;
  dynamics.normalized_states(observations, states);
  dynamics.normalized_targets(observations, next_observations, targets);
  const int w = dynamics.input_width();
  Mat input(w + D, B * (L + 1));
  for (Eigen::Index l = 0; l <= L; ++l) {
    input.block(0, l * B, w, B) = states;
    input.block(w, l * B, D, B) = l == 0 ? Mat(skills) : Mat(alt.middleCols((l - 1) * B, B));
  }
  typename nn::Mlp<Scalar>::Workspace mlp_ws;
  const Mat& out = dynamics.network().forward(input, mlp_ws);
  const auto& head = dynamics.head();
  const int K = head.components(), d = head.target_dim();
  std::vector<double> ell(static_cast<std::size_t>(B * (L + 1)));
  for (Eigen::Index c = 0; c < out.cols(); ++c) {
    const Eigen::Index i = c % B;
    double logit_max = -INFINITY;
    for (int k = 0; k < K; ++k) logit_max = std::max(logit_max, double(out(k, c)));
    double logit_sum = 0;
    for (int k = 0; k < K; ++k) logit_sum += std::exp(double(out(k, c)) - logit_max);
    std::vector<double> a(static_cast<std::size_t>(K));
    for (int k = 0; k < K; ++k) {
      double lp = double(out(k, c)) - logit_max - std::log(logit_sum);
      for (int e = 0; e < d; ++e) {
        double sigma = 1.0;
        if (head.learned()) {
          const double u = out(head.std_row(k) + e, c);
          sigma = std::clamp(std::log1p(std::exp(-std::abs(u))) + std::max(u, 0.0), head.std_min(), head.std_max());
        }
        const double z = (double(targets(e, i)) - double(out(head.mean_row(k) + e, c))) / sigma;
        lp += -0.5 * z * z - std::log(sigma) - 0.5 * std::log(2.0 * 3.14159265358979323846);
      }
      a[static_cast<std::size_t>(k)] = lp;
    }
    const double m = *std::max_element(a.begin(), a.end());
    double s = 0;
    for (double v : a) s += std::exp(v - m);
    ell[static_cast<std::size_t>(c)] = m + std::log(s);
  }
  for (Eigen::Index i = 0; i < B; ++i) {
    double denominator = 1.0;
    for (Eigen::Index l = 1; l <= L; ++l)
      denominator += std::exp(
          std::clamp(ell[static_cast<std::size_t>(l * B + i)] - ell[static_cast<std::size_t>(i)], -50.0, 50.0));
    rewards(i) = Scalar(std::log(double(L + 1)) - std::log(denominator));
  }
}

}  // namespace naive

static_assert(Reward<DadsReward<SkillDynamics<float>, DiscreteUniformPrior>>);
static_assert(Reward<DadsReward<SkillDynamics<float>, ContinuousUniformPrior>>);

}  // namespace roel::dads
