#pragma once
/// A multilayer perceptron over batches: features × batch, one GEMM per layer.
///
/// Layer sizes are run-time values (see docs/architecture.md, "Why run-time layer sizes"):
/// the networks that matter are (512, 512) wide, where the GEMMs dominate and compile-time
/// sizes buy nothing, while configs and checkpoints need to choose sizes without recompiling.
///
/// All parameters live in one contiguous vector (layer by layer: W then b, W column-major), so
/// Adam, Polyak averaging, checksums and copies are single vector operations; `weight(l)` and
/// `bias(l)` are views into it.
///
/// Every product goes through nn::gemm in the network's `precision()` (fp32 by default; bf16
/// products with fp32 accumulation where asked for, nn/gemm.hpp); parameters stay fp32.
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/nn/activation.hpp"
#include "roel/nn/gemm.hpp"
#include "roel/nn/init.hpp"

namespace roel::nn {

/// The architecture of an MLP: input width, hidden widths, output width, activations.
struct MlpShape {
  int inputs = 0;
  std::vector<int> hidden;
  int outputs = 0;
  Activation hidden_activation = Activation::relu;
  Activation output_activation = Activation::identity;

  bool operator==(const MlpShape&) const = default;

  /// Widths of every layer boundary: inputs, hidden..., outputs.
  std::vector<int> widths() const {
    std::vector<int> w{inputs};
    w.insert(w.end(), hidden.begin(), hidden.end());
    w.push_back(outputs);
    return w;
  }
  void validate() const {
    if (inputs <= 0) throw Error::invalid("MlpShape", "inputs", inputs, "a positive width");
    if (outputs <= 0) throw Error::invalid("MlpShape", "outputs", outputs, "a positive width");
    for (int h : hidden)
      if (h <= 0) throw Error::invalid("MlpShape", "hidden", h, "positive widths");
  }
};

template <class Scalar = float>
class Mlp {
 public:
  using Mat = MatrixT<Scalar>;
  using Vec = VectorT<Scalar>;
  using MatMap = Eigen::Map<Mat>;
  using ConstMatMap = Eigen::Map<const Mat>;
  using VecMap = Eigen::Map<Vec>;
  using ConstVecMap = Eigen::Map<const Vec>;

  /// Per-batch buffers of one forward/backward pass. Reusing a workspace at the same batch
  /// size allocates nothing; each network call that needs a backward pass owns one.
  struct Workspace {
    std::vector<Mat> activations;  ///< [0] = input copy, [l+1] = output of layer l
    std::vector<Mat> deltas;       ///< [l] = dL/d(pre-activation of layer l)
    Mat input_gradient;
  };

  Mlp() = default;

  /// A network with zero parameters (to be loaded or initialized).
  explicit Mlp(MlpShape shape) : shape_(std::move(shape)) {
    shape_.validate();
    const auto w = shape_.widths();
    Eigen::Index offset = 0;
    for (std::size_t l = 0; l + 1 < w.size(); ++l) {
      layers_.push_back({w[l], w[l + 1], offset, offset + Eigen::Index(w[l]) * w[l + 1]});
      offset += Eigen::Index(w[l]) * w[l + 1] + w[l + 1];
    }
    parameters_ = Vec::Zero(offset);
  }

  /// A network initialized from `rng` (every layer with `init`, biases zero).
  Mlp(MlpShape shape, Init init, Rng& rng) : Mlp(std::move(shape)) {
    for (int l = 0; l < layer_count(); ++l) initialize(init, weight(l), rng);
  }

  const MlpShape& shape() const noexcept { return shape_; }
  int layer_count() const noexcept { return static_cast<int>(layers_.size()); }
  int inputs() const noexcept { return shape_.inputs; }
  int outputs() const noexcept { return shape_.outputs; }
  Eigen::Index parameter_count() const noexcept { return parameters_.size(); }

  /// The precision of the network's products; bf16 throws where it cannot run (nn/gemm.hpp).
  /// Not part of the parameters: copies keep it, loads and checkpoints do not touch it.
  Precision precision() const noexcept { return precision_; }
  void set_precision(Precision precision, std::string_view where = "Mlp") {
    require_precision(precision, where);
    precision_ = precision;
  }

  Vec& parameters() noexcept { return parameters_; }
  const Vec& parameters() const noexcept { return parameters_; }

  MatMap weight(int l) { return weight_view(parameters_.data(), l); }
  ConstMatMap weight(int l) const { return weight_view(parameters_.data(), l); }
  VecMap bias(int l) { return bias_view(parameters_.data(), l); }
  ConstVecMap bias(int l) const { return bias_view(parameters_.data(), l); }

  /// Views of layer l inside any flat vector laid out like the parameters (e.g. a gradient).
  MatMap weight_view(Scalar* flat, int l) const {
    const Layer& L = layers_[l];
    return MatMap(flat + L.weight_offset, L.outputs, L.inputs);
  }
  ConstMatMap weight_view(const Scalar* flat, int l) const {
    const Layer& L = layers_[l];
    return ConstMatMap(flat + L.weight_offset, L.outputs, L.inputs);
  }
  VecMap bias_view(Scalar* flat, int l) const {
    const Layer& L = layers_[l];
    return VecMap(flat + L.bias_offset, L.outputs);
  }
  ConstVecMap bias_view(const Scalar* flat, int l) const {
    const Layer& L = layers_[l];
    return ConstVecMap(flat + L.bias_offset, L.outputs);
  }

  Activation activation_of(int l) const noexcept {
    return l + 1 == layer_count() ? shape_.output_activation : shape_.hidden_activation;
  }

  /// Forward pass over a batch `x` (inputs × n). Keeps what backward needs in `ws` and
  /// returns the output (outputs × n), which stays valid until the next call with `ws`.
  const Mat& forward(const Eigen::Ref<const Mat>& x, Workspace& ws) const {
    if (x.rows() != inputs())
      throw Error::invalid("Mlp::forward", "input rows", x.rows(),
                           "the network's input width " + std::to_string(inputs()));
    ws.activations.resize(layers_.size() + 1);
    ws.activations[0] = x;
    for (int l = 0; l < layer_count(); ++l) layer_forward(l, ws.activations[l], ws.activations[l + 1]);
    return ws.activations.back();
  }

  /// One layer: out = act(W·in + b), one GEMM plus one fused elementwise pass.
  template <class In>
  void layer_forward(int l, const Eigen::MatrixBase<In>& in, Mat& out) const {
    out.resize(layers_[l].outputs, in.cols());
    gemm(precision_, weight(l), in, out);
    out.colwise() += bias(l);
    activate(activation_of(l), out);
  }

  /// Backward pass for the last `forward` on `ws`, given dL/dy (outputs × n).
  /// Writes dL/dθ into `gradient` (same layout as parameters(); overwritten, or added to when
  /// `accumulate`) unless it is null, and dL/dx into ws.input_gradient when `input_gradient`.
  void backward(const Eigen::Ref<const Mat>& output_gradient, Workspace& ws, Vec* gradient, bool input_gradient = false,
                bool accumulate = false) const {
    const int L = layer_count();
    if (ws.activations.size() != layers_.size() + 1)
      throw Error("Mlp::backward: called without a forward pass on this workspace");
    const Eigen::Index n = ws.activations[0].cols();
    if (output_gradient.rows() != outputs() || output_gradient.cols() != n)
      throw Error::invalid("Mlp::backward", "output gradient shape",
                           std::to_string(output_gradient.rows()) + "x" + std::to_string(output_gradient.cols()),
                           "outputs × batch of the last forward");
    if (gradient != nullptr && gradient->size() != parameter_count()) {
      if (accumulate) throw Error("Mlp::backward: gradient to accumulate into has the wrong size");
      gradient->setZero(parameter_count());
    }
    ws.deltas.resize(layers_.size());
    ws.deltas[L - 1] = output_gradient;
    activation_backward(activation_of(L - 1), ws.activations[L], ws.deltas[L - 1]);
    for (int l = L - 1; l >= 0; --l) {
      const Mat& delta = ws.deltas[l];
      if (gradient != nullptr) {
        auto gw = weight_view(gradient->data(), l);
        auto gb = bias_view(gradient->data(), l);
        gemm(precision_, delta, ws.activations[l].transpose(), gw, accumulate);
        if (accumulate)
          gb.noalias() += delta.rowwise().sum();
        else
          gb.noalias() = delta.rowwise().sum();
      }
      if (l > 0) {
        Mat& below = ws.deltas[l - 1];
        below.resize(layers_[l].inputs, n);
        gemm(precision_, weight(l).transpose(), delta, below);
        activation_backward(activation_of(l - 1), ws.activations[l], below);
      } else if (input_gradient) {
        ws.input_gradient.resize(inputs(), n);
        gemm(precision_, weight(0).transpose(), delta, ws.input_gradient);
      }
    }
  }

  /// Same architecture (used to check loads and transfers).
  bool same_shape(const Mlp& other) const noexcept { return shape_ == other.shape_; }

  /// A copy in another scalar type (tests run gradient checks in double).
  template <class Other>
  Mlp<Other> cast() const {
    Mlp<Other> out(shape_);
    out.parameters() = parameters_.template cast<Other>();
    return out;
  }

 private:
  struct Layer {
    int inputs;
    int outputs;
    Eigen::Index weight_offset;
    Eigen::Index bias_offset;
  };

  MlpShape shape_;
  std::vector<Layer> layers_;
  Vec parameters_;
  Precision precision_ = Precision::fp32;
};

/// Polyak (soft) target update: θ_target ← (1 − τ)·θ_target + τ·θ_source.
template <class Scalar>
void soft_update(Mlp<Scalar>& target, const Mlp<Scalar>& source, Scalar tau) {
  if (!target.same_shape(source)) throw Error("soft_update: networks differ in shape");
  target.parameters() = (Scalar(1) - tau) * target.parameters() + tau * source.parameters();
}

}  // namespace roel::nn
