#pragma once
/// Losses over a batch (features × batch), each returning its value and writing dL/dprediction.
#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/types.hpp"

namespace roel::nn {

/// L = mean over the batch of ½·Σ_features (prediction − target)²; the ½ makes dL/dŷ = (ŷ − y)/n.
/// (The mean is over columns, so the loss of one sample does not depend on the batch size.)
template <class Scalar>
Scalar half_squared_error(const Eigen::Ref<const MatrixT<Scalar>>& prediction,
                          const Eigen::Ref<const MatrixT<Scalar>>& target, MatrixT<Scalar>& gradient) {
  if (prediction.rows() != target.rows() || prediction.cols() != target.cols())
    throw Error("half_squared_error: prediction and target shapes differ");
  const Scalar n = Scalar(prediction.cols());
  gradient = (prediction - target) / n;
  return Scalar(0.5) * (prediction - target).squaredNorm() / n;
}

}  // namespace roel::nn
