#pragma once
/// Adam (Kingma & Ba 2015) on a flat parameter vector, with PyTorch's exact semantics:
///   m ← β1·m + (1−β1)·g,  v ← β2·v + (1−β2)·g²,
///   θ ← θ − (lr / (1−β1ᵗ)) · m / (√v / √(1−β2ᵗ) + ε).
/// `weight_decay` adds λ·θ to the gradient first (PyTorch's L2, not AdamW).
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/types.hpp"

namespace roel::nn {

struct AdamOptions {
  double learning_rate = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
  double weight_decay = 0.0;
};

template <class Scalar = float>
class Adam {
 public:
  using Vec = VectorT<Scalar>;

  Adam() = default;
  explicit Adam(Eigen::Index parameter_count, AdamOptions options = {})
      : options_(options), m_(Vec::Zero(parameter_count)), v_(Vec::Zero(parameter_count)) {}

  /// One update of `parameters` with `gradient` (both of the size given at construction).
  void step(Vec& parameters, const Vec& gradient) {
    if (parameters.size() != m_.size() || gradient.size() != m_.size())
      throw Error("Adam::step: parameter/gradient size differs from the optimizer's");
    ++steps_;
    const double bias1 = 1.0 - std::pow(options_.beta1, static_cast<double>(steps_));
    const double bias2 = 1.0 - std::pow(options_.beta2, static_cast<double>(steps_));
    const Scalar b1 = Scalar(options_.beta1), b2 = Scalar(options_.beta2);
    const Scalar step_size = Scalar(options_.learning_rate / bias1);
    const Scalar inv_sqrt_bias2 = Scalar(1.0 / std::sqrt(bias2));
    const Scalar eps = Scalar(options_.epsilon);
    if (options_.weight_decay != 0.0) {
      const Scalar wd = Scalar(options_.weight_decay);
      m_.array() = b1 * m_.array() + (Scalar(1) - b1) * (gradient.array() + wd * parameters.array());
      v_.array() = b2 * v_.array() + (Scalar(1) - b2) * (gradient.array() + wd * parameters.array()).square();
    } else {
      m_.array() = b1 * m_.array() + (Scalar(1) - b1) * gradient.array();
      v_.array() = b2 * v_.array() + (Scalar(1) - b2) * gradient.array().square();
    }
    parameters.array() -= step_size * m_.array() / (v_.array().sqrt() * inv_sqrt_bias2 + eps);
  }

  /// Forget the moments (POET resets the optimizer when a pair adopts a transferred agent).
  void reset() {
    m_.setZero();
    v_.setZero();
    steps_ = 0;
  }

  AdamOptions& options() noexcept { return options_; }
  const AdamOptions& options() const noexcept { return options_; }
  std::int64_t steps() const noexcept { return steps_; }
  // State access for checkpoints.
  Vec& first_moment() noexcept { return m_; }
  Vec& second_moment() noexcept { return v_; }
  const Vec& first_moment() const noexcept { return m_; }
  const Vec& second_moment() const noexcept { return v_; }
  void set_steps(std::int64_t steps) noexcept { steps_ = steps; }

 private:
  AdamOptions options_;
  Vec m_;
  Vec v_;
  std::int64_t steps_ = 0;
};

}  // namespace roel::nn
