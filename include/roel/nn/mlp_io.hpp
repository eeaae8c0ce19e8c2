#pragma once
/// MLP parameters as safetensors tensors, named and laid out as a PyTorch `nn.Linear` stack:
/// `<prefix>.<l>.weight` [out, in] row-major and `<prefix>.<l>.bias` [out], so
/// `torch.nn.Linear(in, out).load_state_dict({"weight": ..., "bias": ...})` takes them as is.
#include <string>

#include "roel/core/error.hpp"
#include "roel/io/safetensors.hpp"
#include "roel/nn/mlp.hpp"

namespace roel::nn {

inline void append_tensors(io::TensorFile& file, const Mlp<float>& mlp, const std::string& prefix) {
  for (int l = 0; l < mlp.layer_count(); ++l) {
    const auto w = mlp.weight(l);
    io::Tensor weight{prefix + "." + std::to_string(l) + ".weight", {w.rows(), w.cols()}, {}};
    weight.data.resize(static_cast<std::size_t>(w.size()));
    // Row-major [out, in] is the column-major storage of Wᵀ.
    Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(weight.data.data(), w.rows(),
                                                                                      w.cols()) = w;
    const auto b = mlp.bias(l);
    io::Tensor bias{
        prefix + "." + std::to_string(l) + ".bias", {b.size()}, std::vector<float>(b.data(), b.data() + b.size())};
    file.tensors.push_back(std::move(weight));
    file.tensors.push_back(std::move(bias));
  }
}

/// Loads `mlp`'s parameters from `file`; the shapes must match the network's exactly.
inline void load_tensors(Mlp<float>& mlp, const io::TensorFile& file, const std::string& prefix,
                         const std::string& where) {
  for (int l = 0; l < mlp.layer_count(); ++l) {
    auto w = mlp.weight(l);
    auto b = mlp.bias(l);
    const std::string wname = prefix + "." + std::to_string(l) + ".weight";
    const std::string bname = prefix + "." + std::to_string(l) + ".bias";
    const io::Tensor* wt = file.find(wname);
    const io::Tensor* bt = file.find(bname);
    if (wt == nullptr || bt == nullptr)
      throw Error(where + ": tensor '" + (wt == nullptr ? wname : bname) + "' is missing");
    const std::vector<std::int64_t> wshape{w.rows(), w.cols()}, bshape{b.size()};
    auto shape_text = [](const std::vector<std::int64_t>& s) {
      std::string out = "[";
      for (std::size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
      return out + "]";
    };
    if (wt->shape != wshape)
      throw Error::invalid(where, wname, shape_text(wt->shape),
                           "shape " + shape_text(wshape) + " (other network shape?)");
    if (bt->shape != bshape)
      throw Error::invalid(where, bname, shape_text(bt->shape),
                           "shape " + shape_text(bshape) + " (other network shape?)");
    w = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(wt->data.data(),
                                                                                                w.rows(), w.cols());
    b = Eigen::Map<const Eigen::VectorXf>(bt->data.data(), b.size());
  }
}

}  // namespace roel::nn
