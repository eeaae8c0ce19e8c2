#pragma once
/// POET's reproduction rules (Wang et al. 2019 §3; Enhanced POET 2020 §3; ROEL appendix A.2) as
/// pure functions of scores: which parents reproduce, which children pass the minimal criterion,
/// in which order they are offered admission, which agent a child starts from, whether it is
/// admitted, and how many of the oldest pairs retire. They take scores, not environments, so a
/// test can decide a reproduction step from a hand-built matrix; the loop (poet/loop.hpp)
/// evaluates the scores and applies the decisions.
#include <algorithm>
#include <cstddef>
#include <numeric>
#include <optional>
#include <vector>

namespace roel::poet {

/// The minimal criterion (Brant & Stanley 2017): an environment is neither too hard nor too
/// easy for an agent when its score lies in [lower, upper].
inline bool minimal_criterion(double score, double lower, double upper) { return score >= lower && score <= upper; }

/// The bound of the minimal criterion that refused a score.
enum class McBound { lower, upper };

/// Which bound refuses `score`, or nothing when it passes. NaN counts as below: it is no score.
inline std::optional<McBound> refused_by(double score, double lower, double upper) {
  if (minimal_criterion(score, lower, upper)) return std::nullopt;
  return score > upper ? McBound::upper : McBound::lower;
}

/// The parents that may reproduce: the indices of `scores` (each active pair's latest
/// self-score) at or above the reproduction threshold, in order.
inline std::vector<std::size_t> eligible_parents(const std::vector<double>& scores, double reproduction_threshold) {
  std::vector<std::size_t> eligible;
  for (std::size_t i = 0; i < scores.size(); ++i)
    if (scores[i] >= reproduction_threshold) eligible.push_back(i);
  return eligible;
}

/// The order in which children that passed the minimal criterion are offered admission: most
/// novel first, ties in candidate order (a stable sort, as the reference's).
inline std::vector<std::size_t> admission_order(const std::vector<double>& novelty) {
  std::vector<std::size_t> order(novelty.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return novelty[a] > novelty[b]; });
  return order;
}

/// A child's initial agent: which active agent (by index), as it is or fine-tuned by one
/// training step in the child's environment, and the score it reached there.
struct InitialAgentChoice {
  std::size_t source = 0;
  bool fine_tuned = false;
  double score = 0.0;
};

/// The best proposal for a child's initial agent (Enhanced POET's `evaluate_transfer` over all
/// active agents). `proposal_scores[2s]` is source s as it is, `[2s + 1]` source s fine-tuned;
/// the highest score wins, the first one on ties (and a NaN score never wins over the first).
inline InitialAgentChoice best_initial_agent(const std::vector<double>& proposal_scores) {
  std::size_t best = 0;
  for (std::size_t j = 1; j < proposal_scores.size(); ++j)
    if (proposal_scores[j] > proposal_scores[best]) best = j;
  return {best / 2, best % 2 == 1, proposal_scores.at(best)};
}

/// A child offered admission: admitted when its initial agent's score passes the minimal
/// criterion, else refused by the bound it missed.
struct AdmissionDecision {
  InitialAgentChoice initial_agent;
  std::optional<McBound> refused_by;
  bool admitted() const noexcept { return !refused_by; }
};

inline AdmissionDecision admission(const InitialAgentChoice& initial_agent, double mc_lower, double mc_upper) {
  return {initial_agent, roel::poet::refused_by(initial_agent.score, mc_lower, mc_upper)};
}

/// How many of the oldest active pairs retire to the archive: those over capacity.
inline std::size_t retirements(std::size_t active, int capacity) {
  const std::size_t kept = static_cast<std::size_t>(std::max(capacity, 0));
  return active > kept ? active - kept : 0;
}

}  // namespace roel::poet
