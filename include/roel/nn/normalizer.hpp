#pragma once
/// Running mean/variance standardization with TF batch-normalization semantics (no learned
/// scale or offset), as the DADS reference normalizes the skill dynamics' input and target.
///
/// Training mode standardizes a batch with its own mean and (biased) variance and moves the
/// running statistics toward them:  μ ← m·μ + (1 − m)·μ_batch,  σ² ← m·σ² + (1 − m)·σ²_batch
/// (TF's defaults m = 0.99, ε = 1e-3; running statistics start at μ = 0, σ² = 1).
/// Inference mode (`apply`) uses the running statistics and leaves them untouched — the
/// intrinsic reward is computed this way, so that it does not depend on the batch it is in.
#include <cmath>
#include <string>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/types.hpp"

namespace roel::nn {

/// Options of a `Normalizer`: TF's batch-normalization defaults.
struct NormalizerOptions {
  double momentum = 0.99;
  double epsilon = 1e-3;

  void validate() const {
    if (!(momentum >= 0.0 && momentum < 1.0))
      throw Error::invalid("Normalizer", "momentum", momentum, "a value in [0, 1)");
    if (!(epsilon > 0.0)) throw Error::invalid("Normalizer", "epsilon", epsilon, "a positive value");
  }
};

/// Per-feature running mean and variance over batches laid out features × batch.
template <class Scalar = float>
class Normalizer {
 public:
  using Mat = MatrixT<Scalar>;
  using Vec = VectorT<Scalar>;

  Normalizer() = default;
  explicit Normalizer(int dim, NormalizerOptions options = {})
      : options_(options), mean_(Vec::Zero(dim)), variance_(Vec::Ones(dim)) {
    if (dim < 0) throw Error::invalid("Normalizer", "dim", dim, "a non-negative width");
    options_.validate();
    refresh_scale();
  }

  int dim() const noexcept { return static_cast<int>(mean_.size()); }
  const NormalizerOptions& options() const noexcept { return options_; }
  const Vec& mean() const noexcept { return mean_; }
  const Vec& variance() const noexcept { return variance_; }

  /// Replaces the running statistics (checkpoint loads, tests).
  void set_statistics(const Vec& mean, const Vec& variance) {
    if (mean.size() != mean_.size() || variance.size() != variance_.size())
      throw Error::invalid("Normalizer::set_statistics", "size", mean.size(),
                           std::to_string(mean_.size()) + " (the normalizer's width)");
    if ((variance.array() < Scalar(0)).any()) throw Error("Normalizer::set_statistics: a variance is negative");
    mean_ = mean;
    variance_ = variance;
    refresh_scale();
  }

  /// The batch's per-feature mean and biased variance (what TF normalizes a 2-D batch with).
  static void batch_statistics(const Eigen::Ref<const Mat>& batch, Vec& mean, Vec& variance) {
    if (batch.cols() == 0) throw Error("Normalizer: empty batch");
    mean = batch.rowwise().mean();
    variance = (batch.colwise() - mean).array().square().rowwise().mean().matrix();
  }

  /// Training mode: `out` = batch standardized with its own statistics; the running
  /// statistics move toward them. `out` may not alias `batch`.
  void normalize_batch(const Eigen::Ref<const Mat>& batch, Mat& out) {
    check_rows(batch.rows(), "normalize_batch");
    batch_statistics(batch, batch_mean_, batch_variance_);
    update(batch_mean_, batch_variance_);
    out.resize(batch.rows(), batch.cols());
    // σ into the scratch first: a broadcast expression would be evaluated into a temporary.
    batch_variance_ = (batch_variance_.array() + Scalar(options_.epsilon)).sqrt().matrix();
    out.noalias() = ((batch.colwise() - batch_mean_).array().colwise() / batch_variance_.array()).matrix();
  }

  /// Moves the running statistics toward a batch's without standardizing anything.
  void update(const Eigen::Ref<const Mat>& batch) {
    check_rows(batch.rows(), "update");
    batch_statistics(batch, batch_mean_, batch_variance_);
    update(batch_mean_, batch_variance_);
  }

  /// Inference mode: (x − μ) / √(σ² + ε) with the running statistics; `out` may be a block.
  template <class Out>
  void apply(const Eigen::Ref<const Mat>& x, Eigen::MatrixBase<Out>& out) const {
    check_rows(x.rows(), "apply");
    out.noalias() = ((x.colwise() - mean_).array().colwise() * inverse_scale_.array()).matrix();
  }
  Mat apply(const Eigen::Ref<const Mat>& x) const {
    Mat out(x.rows(), x.cols());
    apply(x, out);
    return out;
  }

  /// The inverse of `apply`: x·√(σ² + ε) + μ.
  template <class Out>
  void denormalize(const Eigen::Ref<const Mat>& x, Eigen::MatrixBase<Out>& out) const {
    check_rows(x.rows(), "denormalize");
    out.noalias() = ((x.array().colwise() * scale_.array()).colwise() + mean_.array()).matrix();
  }

  /// √(σ² + ε) per feature, and its inverse (cached: broadcasting a plain vector lets Eigen
  /// apply the normalizer without a temporary, so inference allocates nothing).
  const Vec& scale() const noexcept { return scale_; }
  const Vec& inverse_scale() const noexcept { return inverse_scale_; }

 private:
  void update(const Vec& batch_mean, const Vec& batch_variance) {
    const Scalar m = Scalar(options_.momentum);
    mean_ = m * mean_ + (Scalar(1) - m) * batch_mean;
    variance_ = m * variance_ + (Scalar(1) - m) * batch_variance;
    refresh_scale();
  }
  void refresh_scale() {
    scale_ = (variance_.array() + Scalar(options_.epsilon)).sqrt().matrix();
    inverse_scale_ = scale_.cwiseInverse();
  }
  void check_rows(Eigen::Index rows, const char* what) const {
    if (rows != mean_.size())
      throw Error::invalid(std::string("Normalizer::") + what, "rows", rows,
                           std::to_string(mean_.size()) + " (the normalizer's width)");
  }

  NormalizerOptions options_;
  Vec mean_;
  Vec variance_;
  Vec scale_, inverse_scale_;
  Vec batch_mean_, batch_variance_;  // scratch, so training allocates nothing after the first call
};

}  // namespace roel::nn
