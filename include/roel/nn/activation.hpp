#pragma once
/// Elementwise activations of a dense layer, applied to a whole batch at once.
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "roel/core/error.hpp"

namespace roel::nn {

enum class Activation { identity, relu, tanh };

inline std::string_view to_string(Activation activation) noexcept {
  switch (activation) {
    case Activation::identity: return "identity";
    case Activation::relu: return "relu";
    case Activation::tanh: return "tanh";
  }
  return "identity";
}

inline Activation activation_from_string(std::string_view name) {
  if (name == "identity" || name == "linear") return Activation::identity;
  if (name == "relu") return Activation::relu;
  if (name == "tanh") return Activation::tanh;
  throw Error::invalid("activation", "name", name, "one of identity, relu, tanh");
}

/// a ← act(a), in place over the batch.
template <class Derived>
void activate(Activation activation, Eigen::MatrixBase<Derived>& a) {
  switch (activation) {
    case Activation::identity: break;
    case Activation::relu: a = a.cwiseMax(typename Derived::Scalar(0)); break;
    case Activation::tanh: a = a.array().tanh().matrix(); break;
  }
}

/// g ← g ⊙ act'(z), written in terms of the activation's output y = act(z) so that the forward
/// pass need not keep pre-activations: relu' = [y > 0], tanh' = 1 − y².
template <class DerivedY, class DerivedG>
void activation_backward(Activation activation, const Eigen::MatrixBase<DerivedY>& y, Eigen::MatrixBase<DerivedG>& g) {
  using Scalar = typename DerivedG::Scalar;
  switch (activation) {
    case Activation::identity: break;
    case Activation::relu: g = (y.array() > Scalar(0)).select(g, Scalar(0)); break;
    case Activation::tanh: g = (g.array() * (Scalar(1) - y.array().square())).matrix(); break;
  }
}

}  // namespace roel::nn
