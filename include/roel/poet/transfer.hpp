#pragma once
/// POET's transfer rule (Enhanced POET, `es.py` `update_dicts_after_transfer`) as pure
/// functions of scores. Every agent is tried in every other active environment (a direct
/// transfer); a source whose direct score beats the target's threshold (the best of its recent
/// self-scores) is screened in and fine-tuned there (a proposal); the target adopts the best
/// proposal that beats its threshold — or, under roel 0.1's rule, the best of direct and
/// fine-tuned scores. Every target is decided from the same scores, then all adopt at once.
#include <algorithm>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace roel::poet {

/// Which transfers may be adopted (PoetConfig::transfer_rule).
enum class TransferRule {
  proposals,            ///< Enhanced POET: only fine-tuned proposals
  direct_or_proposals,  ///< roel 0.1: the best of direct and fine-tuned scores
};

/// One (target, source) cell of the transfer matrices, by active-pair index.
struct TransferCell {
  std::size_t target = 0;
  std::size_t source = 0;
};

/// The sources screened in for fine-tuning: every cell of `direct` (direct(t, s), the score of
/// agent s in environment t; the diagonal is unused) that beats `thresholds[t]`, target by
/// target, sources in order.
inline std::vector<TransferCell> screened_for_fine_tuning(const Eigen::MatrixXd& direct,
                                                          const std::vector<double>& thresholds) {
  std::vector<TransferCell> screened;
  for (Eigen::Index t = 0; t < direct.rows(); ++t)
    for (Eigen::Index s = 0; s < direct.cols(); ++s)
      if (s != t && direct(t, s) > thresholds[static_cast<std::size_t>(t)])
        screened.push_back({static_cast<std::size_t>(t), static_cast<std::size_t>(s)});
  return screened;
}

/// What a target adopts and why: the source, whether fine-tuned, its score and the threshold it
/// beat. `proposal` indexes the fine-tuned proposals (the screened cells) when fine-tuned.
struct TransferDecision {
  std::size_t target = 0;
  std::size_t source = 0;
  bool fine_tuned = false;
  double score = 0.0;
  double threshold = 0.0;
  std::size_t proposal = 0;
};

/// Each target's adoption, if any: the best direct score (when `rule` adopts direct transfers)
/// and the best fine-tuned score of its screened sources (`tuned[k]` for `screened[k]`) are
/// compared with its threshold; the better one above it is adopted, the fine-tuned one on ties.
/// Best means highest, the first in source order on ties.
inline std::vector<TransferDecision> transfer_decisions(const Eigen::MatrixXd& direct,
                                                        const std::vector<double>& thresholds,
                                                        const std::vector<TransferCell>& screened,
                                                        const std::vector<double>& tuned, TransferRule rule) {
  constexpr double none = -std::numeric_limits<double>::infinity();
  std::vector<TransferDecision> decisions;
  for (Eigen::Index t = 0; t < direct.rows(); ++t) {
    const std::size_t target = static_cast<std::size_t>(t);
    const double threshold = thresholds[target];
    std::optional<std::size_t> best_direct, best_tuned;
    for (Eigen::Index s = 0; s < direct.cols(); ++s)
      if (s != t && (!best_direct || direct(t, s) > direct(t, static_cast<Eigen::Index>(*best_direct))))
        best_direct = static_cast<std::size_t>(s);
    for (std::size_t k = 0; k < screened.size(); ++k)
      if (screened[k].target == target && (!best_tuned || tuned[k] > tuned[*best_tuned])) best_tuned = k;
    const double direct_score = best_direct && rule == TransferRule::direct_or_proposals
                                    ? direct(t, static_cast<Eigen::Index>(*best_direct))
                                    : none;
    const double tuned_score = best_tuned ? tuned[*best_tuned] : none;
    if (std::max(direct_score, tuned_score) <= threshold) continue;
    if (tuned_score >= direct_score)
      decisions.push_back({target, screened[*best_tuned].source, true, tuned_score, threshold, *best_tuned});
    else
      decisions.push_back({target, *best_direct, false, direct_score, threshold, 0});
  }
  return decisions;
}

}  // namespace roel::poet
