#pragma once
/// The tanh-squashed Gaussian policy head of SAC (Haarnoja et al. 2018, appendix C), over a
/// batch (action_dim × n).
///
/// The network emits 2·A rows per sample: rows [0, A) are the mean μ, rows [A, 2A) the raw
/// log standard deviation, clipped to [−20, 2] as in TF-Agents/DADS (state-dependent std).
/// An action is reparameterized, a = tanh(u), u = μ + σ·ε, ε ~ N(0, I), so a loss of a can be
/// differentiated through μ and σ with ε held fixed. Its log-density is the Gaussian's minus
/// the tanh Jacobian (change of variables, SAC eq. 21):
///   log π(a) = Σᵢ [ −½εᵢ² − log σᵢ − ½ log 2π − log(1 − tanh² uᵢ) ],
///   log(1 − tanh² u) = 2·(log 2 − u − softplus(−2u)),
/// the second form being exact and finite for every u, where 1 − a² underflows to 0 in float
/// once |u| ≳ 9 (then log π would be +∞).
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"

namespace roel::nn {

/// A row vector over the batch (one value per sample).
template <class Scalar>
using RowVectorT = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>;

/// Bounds of the log standard deviation (TF-Agents' and DADS' values).
inline constexpr double log_std_min = -20.0;
inline constexpr double log_std_max = 2.0;

/// softplus(x) = log(1 + eˣ), computed without overflow: max(x, 0) + log1p(e^−|x|).
template <class Derived>
auto softplus(const Eigen::ArrayBase<Derived>& x) {
  using Scalar = typename Derived::Scalar;
  return x.max(Scalar(0)) + (-x.abs()).exp().log1p();
}

/// log(1 − tanh² u) = 2·(log 2 − u − softplus(−2u)), elementwise: the tanh Jacobian term.
template <class Derived>
auto log_tanh_jacobian(const Eigen::ArrayBase<Derived>& u) {
  using Scalar = typename Derived::Scalar;
  return Scalar(2) * (Scalar(std::numbers::ln2) - u - softplus(Scalar(-2) * u));
}

/// log π(tanh(u)) for pre-squash values `pre_tanh` of N(mean, exp(log_std)²), summed over the
/// action dimensions: one value per column. `log_std` must already be clipped.
template <class Scalar>
RowVectorT<Scalar> tanh_gaussian_log_probability(const Eigen::Ref<const MatrixT<Scalar>>& mean,
                                                 const Eigen::Ref<const MatrixT<Scalar>>& log_std,
                                                 const Eigen::Ref<const MatrixT<Scalar>>& pre_tanh) {
  const auto epsilon = ((pre_tanh - mean).array() * (-log_std.array()).exp()).eval();
  const Scalar half_log_two_pi = Scalar(0.5 * std::log(2.0 * std::numbers::pi));
  return (Scalar(-0.5) * epsilon.square() - log_std.array() - half_log_two_pi - log_tanh_jacobian(pre_tanh.array()))
      .matrix()
      .colwise()
      .sum();
}

/// The policy head: turns network outputs (2·A × n) and noise ε (A × n) into actions and their
/// log-probabilities, and back-propagates a loss of both into the network outputs.
///
/// Buffers are members sized on first use, so repeated calls at one batch size allocate nothing.
/// @tparam Scalar float in training; double in the gradient-check tests.
template <class Scalar = float>
class TanhGaussian {
 public:
  using Mat = MatrixT<Scalar>;
  using RowVec = RowVectorT<Scalar>;

  explicit TanhGaussian(int action_dim = 1) : action_dim_(action_dim) {
    if (action_dim <= 0) throw Error::invalid("TanhGaussian", "action_dim", action_dim, "a positive size");
  }

  int action_dim() const noexcept { return action_dim_; }
  /// Rows the network must output: A means then A raw log-stds.
  int head_rows() const noexcept { return 2 * action_dim_; }

  /// Fills `epsilon` with standard normal draws from `rng` (column by column).
  static void draw_noise(Rng& rng, Eigen::Ref<Mat> epsilon) {
    for (Eigen::Index j = 0; j < epsilon.cols(); ++j)
      for (Eigen::Index i = 0; i < epsilon.rows(); ++i) epsilon(i, j) = Scalar(rng.normal());
  }

  /// a = tanh(μ + σ·ε) and log π(a) for every column. ε = 0 gives the deterministic action
  /// tanh(μ) (its log π is then the density at the mode, rarely needed).
  void forward(const Eigen::Ref<const Mat>& head_output, const Eigen::Ref<const Mat>& epsilon) {
    const Eigen::Index n = head_output.cols();
    if (head_output.rows() != head_rows())
      throw Error::invalid("TanhGaussian::forward", "head rows", head_output.rows(),
                           std::to_string(head_rows()) + " (mean and log-std per action)");
    if (epsilon.rows() != action_dim_ || epsilon.cols() != n)
      throw Error::invalid("TanhGaussian::forward", "noise shape",
                           std::to_string(epsilon.rows()) + "x" + std::to_string(epsilon.cols()), "action_dim × batch");
    const auto raw_log_std = head_output.bottomRows(action_dim_);
    mean_ = head_output.topRows(action_dim_);
    log_std_ = raw_log_std.cwiseMax(Scalar(log_std_min)).cwiseMin(Scalar(log_std_max));
    // The clip's gradient is zero outside the bounds (PyTorch's clamp: inclusive inside).
    clip_pass_ = ((raw_log_std.array() >= Scalar(log_std_min)) && (raw_log_std.array() <= Scalar(log_std_max)))
                     .template cast<Scalar>()
                     .matrix();
    std_ = log_std_.array().exp().matrix();
    epsilon_ = epsilon;
    pre_tanh_ = (mean_.array() + std_.array() * epsilon_.array()).matrix();
    actions_ = pre_tanh_.array().tanh().matrix();
    const Scalar half_log_two_pi = Scalar(0.5 * std::log(2.0 * std::numbers::pi));
    // ε is known exactly here, so (u − μ)/σ need not be recomputed.
    log_probabilities_ = (Scalar(-0.5) * epsilon_.array().square() - log_std_.array() - half_log_two_pi -
                          log_tanh_jacobian(pre_tanh_.array()))
                             .matrix()
                             .colwise()
                             .sum();
  }

  /// dL/d(head output) from dL/da (A × n) and dL/d log π (1 × n), for the last forward.
  ///   ∂a/∂u = 1 − a²,  ∂ log π/∂u = −d/du log(1 − tanh² u) = 2a,
  ///   ∂u/∂μ = 1,  ∂u/∂ log σ = σ·ε,  ∂ log π/∂ log σ (direct) = −1,
  ///   and the log-std clip passes the gradient only inside [−20, 2].
  void backward(const Eigen::Ref<const Mat>& action_gradient,
                const Eigen::Ref<const RowVec>& log_probability_gradient) {
    const Eigen::Index n = actions_.cols();
    if (action_gradient.rows() != action_dim_ || action_gradient.cols() != n || log_probability_gradient.cols() != n)
      throw Error("TanhGaussian::backward: gradient shapes differ from the last forward");
    pre_tanh_gradient_ =
        (action_gradient.array() * (Scalar(1) - actions_.array().square()) +
         Scalar(2) * actions_.array() * log_probability_gradient.colwise().replicate(action_dim_).array())
            .matrix();
    head_gradient_.resize(head_rows(), n);
    head_gradient_.topRows(action_dim_) = pre_tanh_gradient_;
    head_gradient_.bottomRows(action_dim_) = ((pre_tanh_gradient_.array() * std_.array() * epsilon_.array() -
                                               log_probability_gradient.colwise().replicate(action_dim_).array()) *
                                              clip_pass_.array())
                                                 .matrix();
  }

  const Mat& actions() const noexcept { return actions_; }
  const RowVec& log_probabilities() const noexcept { return log_probabilities_; }
  const Mat& mean() const noexcept { return mean_; }
  /// The clipped log standard deviation.
  const Mat& log_std() const noexcept { return log_std_; }
  const Mat& pre_tanh() const noexcept { return pre_tanh_; }
  const Mat& head_gradient() const noexcept { return head_gradient_; }

 private:
  int action_dim_;
  Mat mean_, log_std_, clip_pass_, std_, epsilon_, pre_tanh_, actions_;
  RowVec log_probabilities_;
  Mat pre_tanh_gradient_, head_gradient_;
};

}  // namespace roel::nn
