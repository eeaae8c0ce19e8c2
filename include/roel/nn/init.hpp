#pragma once
/// Seeded weight initialization. Biases start at zero in every scheme.
#include <array>
#include <cmath>
#include <utility>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/settings.hpp"

namespace roel::nn {

enum class Init {
  glorot_uniform,  ///< U(±√(6/(fan_in+fan_out))): TF/Keras Dense default, what DADS used.
  he_uniform,      ///< U(±√(6/fan_in)): for ReLU stacks.
  he_normal,       ///< N(0, 2/fan_in).
};

}  // namespace roel::nn

template <>
struct roel::SettingChoices<roel::nn::Init> {
  static constexpr std::array<std::pair<nn::Init, const char*>, 3> values{{{nn::Init::glorot_uniform, "glorot_uniform"},
                                                                           {nn::Init::he_uniform, "he_uniform"},
                                                                           {nn::Init::he_normal, "he_normal"}}};
};

namespace roel::nn {

/// Fills `weight` (fan_out × fan_in) from `rng` in column-major order.
template <class Derived>
void initialize(Init init, Eigen::MatrixBase<Derived>&& weight, Rng& rng) {
  using Scalar = typename Derived::Scalar;
  const double fan_out = static_cast<double>(weight.rows());
  const double fan_in = static_cast<double>(weight.cols());
  for (Eigen::Index j = 0; j < weight.cols(); ++j) {
    for (Eigen::Index i = 0; i < weight.rows(); ++i) {
      double value = 0.0;
      switch (init) {
        case Init::glorot_uniform: {
          const double limit = std::sqrt(6.0 / (fan_in + fan_out));
          value = rng.uniform(-limit, limit);
          break;
        }
        case Init::he_uniform: {
          const double limit = std::sqrt(6.0 / fan_in);
          value = rng.uniform(-limit, limit);
          break;
        }
        case Init::he_normal: value = rng.normal() * std::sqrt(2.0 / fan_in); break;
      }
      weight(i, j) = static_cast<Scalar>(value);
    }
  }
}

}  // namespace roel::nn
