#pragma once
/// Centered ranks, the rank transform both ES' fitness shaping and PATA-EC use.
#include <algorithm>
#include <numeric>
#include <vector>

#include <Eigen/Core>

namespace roel {

/// Centered ranks: rank r ∈ {0, …, n−1} of each value (ties broken by position, a stable
/// sort, as the reference) mapped to r/(n−1) − 0.5 ∈ [−0.5, 0.5]. With n = 1 the reference
/// divides by zero (NaN); a single value has no ordering, so its centered rank is 0.
inline Eigen::VectorXd centered_ranks(const Eigen::VectorXd& values) {
  const Eigen::Index n = values.size();
  Eigen::VectorXd ranks = Eigen::VectorXd::Zero(n);
  if (n <= 1) return ranks;
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return values(a) < values(b); });
  for (Eigen::Index r = 0; r < n; ++r)
    ranks(order[static_cast<std::size_t>(r)]) = static_cast<double>(r) / static_cast<double>(n - 1) - 0.5;
  return ranks;
}

}  // namespace roel
