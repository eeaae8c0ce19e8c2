#pragma once
/// Paper figure 3: the dispersion of skill returns. Each skill's extrinsic returns over many
/// episodes are fitted by a normal distribution (empirical mean and standard deviation);
/// diverse skills have means spread apart, and skills that generalize keep their means when
/// the terrain changes.
#include <algorithm>
#include <cmath>
#include <vector>

#include "roel/core/error.hpp"

namespace roel::eval {

/// N(mean, sd²) fitted to a sample: the empirical mean and the (n − 1) standard deviation.
struct NormalFit {
  double mean = 0.0;
  double sd = 0.0;
  int samples = 0;
  double density(double x) const {
    const double s = std::max(sd, 1e-9);
    const double u = (x - mean) / s;
    return std::exp(-0.5 * u * u) / (s * std::sqrt(2.0 * 3.14159265358979323846));
  }
};

inline NormalFit fit_normal(const std::vector<double>& sample) {
  if (sample.empty()) throw Error("fit_normal: empty sample");
  NormalFit f;
  f.samples = static_cast<int>(sample.size());
  for (double x : sample) f.mean += x;
  f.mean /= f.samples;
  double ss = 0.0;
  for (double x : sample) ss += (x - f.mean) * (x - f.mean);
  f.sd = f.samples > 1 ? std::sqrt(ss / (f.samples - 1)) : 0.0;
  return f;
}

/// The dispersion of a set of skills: the standard deviation of their mean returns (how far
/// apart the fitted normals sit — the paper's "more dispersed" in figure 3).
inline double dispersion_of_means(const std::vector<NormalFit>& fits) {
  if (fits.size() < 2) return 0.0;
  double mean = 0.0;
  for (const auto& f : fits) mean += f.mean;
  mean /= static_cast<double>(fits.size());
  double ss = 0.0;
  for (const auto& f : fits) ss += (f.mean - mean) * (f.mean - mean);
  return std::sqrt(ss / static_cast<double>(fits.size() - 1));
}

/// How much skills changed between two terrains: the mean absolute shift of their fitted means.
inline double mean_shift(const std::vector<NormalFit>& a, const std::vector<NormalFit>& b) {
  if (a.size() != b.size() || a.empty()) throw Error("mean_shift: the two sets of skills differ in size");
  double total = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) total += std::abs(a[k].mean - b[k].mean);
  return total / static_cast<double>(a.size());
}

}  // namespace roel::eval
