#pragma once
/// A mixture of K diagonal Gaussian experts as the output head of an MLP (the DADS skill
/// dynamics' distribution over normalized Δs):
///   q(t) = Σ_k π_k · N(t; μ_k, diag σ_k²),  π = softmax(logits).
///
/// Head layout, rows of the network output (one column per sample):
///   [0, K)                  logits
///   [K + k·d, K + (k+1)·d)  mean μ_k of expert k (d = target_dim)
///   [K + K·d + k·d, …)      raw standard deviation u_k, only with learned variance:
///                           σ_k = clip(softplus(u_k), σ_min, σ_max) (reference: [0.3, 10])
/// With fixed variance (the reference's default) σ = 1 and the head has K + K·d rows.
///
/// Everything is batched: a few column-wise Eigen expressions per expert, no per-sample loops.
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/settings.hpp"
#include "roel/core/types.hpp"

namespace roel::nn {

/// How the experts' standard deviations are chosen.
enum class MixtureVariance {
  fixed_unit,  ///< σ = 1 in normalized target space (reference default, fix_variance = 1)
  learned,     ///< a softplus head per expert, clipped to [σ_min, σ_max]
};

}  // namespace roel::nn

template <>
struct roel::SettingChoices<roel::nn::MixtureVariance> {
  static constexpr std::array<std::pair<nn::MixtureVariance, const char*>, 2> values{
      {{nn::MixtureVariance::fixed_unit, "fixed"}, {nn::MixtureVariance::learned, "learned"}}};
};

namespace roel::nn {

/// The mixture-of-Gaussian-experts head: log-density, its gradient, and point predictions.
template <class Scalar = float>
class MixtureGaussianHead {
 public:
  using Mat = MatrixT<Scalar>;
  using Vec = VectorT<Scalar>;

  MixtureGaussianHead() = default;
  MixtureGaussianHead(int components, int target_dim, MixtureVariance variance = MixtureVariance::fixed_unit,
                      double std_min = 0.3, double std_max = 10.0)
      : components_(components), target_dim_(target_dim), variance_(variance), std_min_(std_min), std_max_(std_max) {
    if (components < 1) throw Error::invalid("MixtureGaussianHead", "components", components, "at least 1");
    if (target_dim < 1) throw Error::invalid("MixtureGaussianHead", "target_dim", target_dim, "at least 1");
    if (!(std_min > 0.0 && std_min < std_max))
      throw Error::invalid("MixtureGaussianHead", "std_min", std_min,
                           "0 < std_min < std_max = " + std::to_string(std_max));
  }

  int components() const noexcept { return components_; }
  int target_dim() const noexcept { return target_dim_; }
  MixtureVariance variance() const noexcept { return variance_; }
  double std_min() const noexcept { return std_min_; }
  double std_max() const noexcept { return std_max_; }
  /// Rows of network output the head reads.
  int output_size() const noexcept { return components_ + components_ * target_dim_ * (learned() ? 2 : 1); }
  bool learned() const noexcept { return variance_ == MixtureVariance::learned; }

  Eigen::Index mean_row(int k) const noexcept { return components_ + Eigen::Index(k) * target_dim_; }
  Eigen::Index std_row(int k) const noexcept { return components_ + Eigen::Index(components_ + k) * target_dim_; }

  /// −½·d·log 2π: the Gaussian normalization every expert shares.
  Scalar log_normalizer() const noexcept { return Scalar(-0.5 * target_dim_ * std::log(2.0 * std::numbers::pi)); }

  /// Per-batch buffers of `log_prob` and `negative_log_likelihood`; reuse at a fixed batch
  /// size allocates nothing.
  struct Scratch {
    Mat terms;  ///< K × n: logit_k + log N_k (shifted)
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> joint_max, logit_max;
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> joint_lse, logit_lse;  ///< training: per-column lse
    Mat sigma;                                                      ///< training, learned σ: one expert's σ (d × n)
  };

  /// log q(t) for every column: `head` (output_size × n), `targets` (d × n), `out` (n).
  /// log q = lse_k(logit_k + log N_k) − lse_k(logit_k), both log-sum-exps max-shifted and
  /// evaluated in one pass over the K × n terms (no temporaries: this runs in the reward kernel).
  void log_prob(const Eigen::Ref<const Mat>& head, const Eigen::Ref<const Mat>& targets, Eigen::Ref<Vec> out,
                Scratch& scratch) const {
    check(head, targets, "log_prob");
    if (out.size() != head.cols())
      throw Error::invalid("MixtureGaussianHead::log_prob", "output size", out.size(),
                           std::to_string(head.cols()) + " (the batch)");
    Mat& terms = scratch.terms;
    expert_log_densities(head, targets, terms);
    const auto logits = head.topRows(components_);
    terms += logits;
    scratch.joint_max = terms.colwise().maxCoeff();
    scratch.logit_max = logits.colwise().maxCoeff();
    out.noalias() =
        ((terms.rowwise() - scratch.joint_max).array().exp().colwise().sum().log() + scratch.joint_max.array() -
         (logits.rowwise() - scratch.logit_max).array().exp().colwise().sum().log() - scratch.logit_max.array() +
         log_normalizer())
            .matrix()
            .transpose();
  }

  /// −mean log q over the batch, and its gradient with respect to the head outputs into
  /// `gradient` (output_size × n). With γ = softmax(logit + log N) (responsibilities):
  ///   ∂/∂logit_k = −(γ_k − π_k)/n,  ∂/∂μ_k = −γ_k (t − μ_k)/σ_k² / n,
  ///   ∂/∂u_k = −γ_k ((t − μ_k)²/σ_k³ − 1/σ_k)·sigmoid(u_k)/n inside the clip range, 0 outside
  ///   (clip_by_value passes no gradient where it clips).
  Scalar negative_log_likelihood(const Eigen::Ref<const Mat>& head, const Eigen::Ref<const Mat>& targets, Mat& gradient,
                                 Scratch& buffers) const {
    check(head, targets, "negative_log_likelihood");
    const Eigen::Index n = head.cols();
    const Scalar inv_n = Scalar(1) / Scalar(n);
    gradient.resize(output_size(), n);
    Mat& scratch = buffers.terms;
    expert_log_densities(head, targets, scratch);
    const auto logits = head.topRows(components_);
    scratch += logits;
    // Responsibilities γ (overwrite scratch) and mixture weights π (gradient rows 0..K).
    column_logsumexp(scratch, buffers.joint_max, buffers.joint_lse);
    column_logsumexp(logits, buffers.logit_max, buffers.logit_lse);
    const auto& joint_lse = buffers.joint_lse;
    const auto& logit_lse = buffers.logit_lse;
    const Scalar loss = -((joint_lse - logit_lse).sum() * inv_n + log_normalizer());
    scratch = (scratch.rowwise() - joint_lse).array().exp().matrix();
    gradient.topRows(components_) = -inv_n * (scratch - (logits.rowwise() - logit_lse).array().exp().matrix());
    for (int k = 0; k < components_; ++k) {
      const auto residual = (targets - head.middleRows(mean_row(k), target_dim_)).array();
      const auto g = scratch.row(k).array();
      if (!learned()) {
        gradient.middleRows(mean_row(k), target_dim_) = ((residual.rowwise() * g) * (-inv_n)).matrix();
      } else {
        const auto u = head.middleRows(std_row(k), target_dim_).array();
        Mat& sigma = buffers.sigma;
        sigma = standard_deviation(u).matrix();
        const auto s = sigma.array();
        gradient.middleRows(mean_row(k), target_dim_) = (((residual / s.square()).rowwise() * g) * (-inv_n)).matrix();
        const auto inside = (s > Scalar(std_min_)) && (s < Scalar(std_max_));
        const auto sigmoid = Scalar(1) / (Scalar(1) + (-u).exp());
        const auto dsigma = ((residual.square() / s.cube() - s.inverse()).rowwise() * g) * sigmoid;
        gradient.middleRows(std_row(k), target_dim_) = inside.select(dsigma * (-inv_n), Scalar(0)).matrix();
      }
    }
    return loss;
  }

  /// The mixture mean Σ_k π_k μ_k per column (what the reference predicts with).
  void mixture_mean(const Eigen::Ref<const Mat>& head, Mat& out) const {
    check_head(head, "mixture_mean");
    const auto logits = head.topRows(components_);
    const Mat weights = (logits.rowwise() - column_logsumexp(logits)).array().exp().matrix();  // π, K × n
    out.setZero(target_dim_, head.cols());
    for (int k = 0; k < components_; ++k)
      out.array() += head.middleRows(mean_row(k), target_dim_).array().rowwise() * weights.row(k).array();
  }

  /// The mean of the most likely expert (largest logit) per column.
  void modal_mean(const Eigen::Ref<const Mat>& head, Mat& out) const {
    check_head(head, "modal_mean");
    out.resize(target_dim_, head.cols());
    for (Eigen::Index j = 0; j < head.cols(); ++j) {
      Eigen::Index k = 0;
      head.col(j).head(components_).maxCoeff(&k);
      out.col(j) = head.col(j).segment(mean_row(static_cast<int>(k)), target_dim_);
    }
  }

  /// σ = clip(softplus(u), σ_min, σ_max), softplus computed without overflow; an unevaluated
  /// array expression, so the kernel can use it in place and training assign it to a buffer.
  template <class Derived>
  auto standard_deviation(const Eigen::ArrayBase<Derived>& u) const {
    return (u.max(Scalar(0)) + (-u.abs()).exp().log1p()).max(Scalar(std_min_)).min(Scalar(std_max_));
  }

  /// Column-wise max-shifted log-sum-exp of a K × n matrix → 1 × n.
  template <class Derived>
  static Eigen::Matrix<Scalar, 1, Eigen::Dynamic> column_logsumexp(const Eigen::MatrixBase<Derived>& x) {
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> m, out;
    column_logsumexp(x, m, out);
    return out;
  }
  /// The same into caller-owned buffers: `max` (the shift) and `out`, both 1 × n.
  template <class Derived>
  static void column_logsumexp(const Eigen::MatrixBase<Derived>& x, Eigen::Matrix<Scalar, 1, Eigen::Dynamic>& max,
                               Eigen::Matrix<Scalar, 1, Eigen::Dynamic>& out) {
    max = x.colwise().maxCoeff();
    out = ((x.rowwise() - max).array().exp().colwise().sum().log() + max.array()).matrix();
  }

 private:
  /// scratch(k, j) = log N(t_j; μ_k, σ_k) + ½·d·log 2π (the shared constant is added once).
  void expert_log_densities(const Eigen::Ref<const Mat>& head, const Eigen::Ref<const Mat>& targets,
                            Mat& scratch) const {
    scratch.resize(components_, head.cols());
    for (int k = 0; k < components_; ++k) {
      const auto mean = head.middleRows(mean_row(k), target_dim_);
      if (!learned()) {
        scratch.row(k).noalias() = Scalar(-0.5) * (targets - mean).colwise().squaredNorm();
      } else {
        // σ as an expression (evaluated twice, allocating nothing): this runs in the kernel.
        const auto u = head.middleRows(std_row(k), target_dim_).array();
        const auto sigma = standard_deviation(u);
        scratch.row(k) =
            (Scalar(-0.5) * ((targets - mean).array() / sigma).square() - sigma.log()).colwise().sum().matrix();
      }
    }
  }

  void check_head(const Eigen::Ref<const Mat>& head, const char* what) const {
    if (head.rows() != output_size())
      throw Error::invalid(std::string("MixtureGaussianHead::") + what, "head rows", head.rows(),
                           std::to_string(output_size()) + " (K + K·d, ×2 for learned σ)");
  }
  void check(const Eigen::Ref<const Mat>& head, const Eigen::Ref<const Mat>& targets, const char* what) const {
    check_head(head, what);
    if (targets.rows() != target_dim_ || targets.cols() != head.cols())
      throw Error::invalid(std::string("MixtureGaussianHead::") + what, "targets shape",
                           std::to_string(targets.rows()) + "x" + std::to_string(targets.cols()),
                           std::to_string(target_dim_) + " × batch of the head");
  }

  int components_ = 4;
  int target_dim_ = 1;
  MixtureVariance variance_ = MixtureVariance::fixed_unit;
  double std_min_ = 0.3;
  double std_max_ = 10.0;
};

}  // namespace roel::nn
