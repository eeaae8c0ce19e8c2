#pragma once
/// How a new environment is characterized and how novel it is (POET's "EC").
///
/// - `PataEc` (Enhanced POET, ROEL's choice): an environment is characterized by how it ranks
///   all agents — the Performance of All Transferred Agents — so environments are alike when
///   they make the same distinctions among agents, whatever their encodings.
/// - `EncodingDistance` (original POET): Euclidean distance between hand-designed encodings.
/// Both score a candidate by the mean distance to its k nearest neighbours among the active and
/// archived environments.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/ranks.hpp"

namespace roel::poet {

/// PATA-EC of one environment: the scores of every agent in it, clipped to the minimal
/// criterion's range (so differences among agents that all fail or all pass easily do not
/// count), then replaced by centered ranks.
inline Eigen::VectorXd pata_ec(const Eigen::VectorXd& agent_scores, double mc_lower, double mc_upper) {
  return centered_ranks(agent_scores.cwiseMax(mc_lower).cwiseMin(mc_upper));
}

/// The mean of the k smallest distances: POET's novelty. k larger than the population uses
/// all of it; an empty population gives 0 (nothing to differ from).
inline double mean_of_k_nearest(std::vector<double> distances, int k) {
  if (k <= 0) throw Error::invalid("novelty", "k", k, "a positive integer");
  if (distances.empty()) return 0.0;
  const std::size_t used = std::min<std::size_t>(static_cast<std::size_t>(k), distances.size());
  const auto end = distances.begin() + static_cast<std::ptrdiff_t>(used);
  std::partial_sort(distances.begin(), end, distances.end());
  return std::accumulate(distances.begin(), end, 0.0) / static_cast<double>(used);
}

/// Novelty of a characterization: mean Euclidean distance to its k nearest neighbours among
/// the columns of `population`.
inline double k_nearest_novelty(const Eigen::VectorXd& candidate, const Eigen::MatrixXd& population, int k) {
  if (population.cols() > 0 && population.rows() != candidate.size())
    throw Error("novelty: characterization sizes differ between candidate and population");
  std::vector<double> distances;
  for (Eigen::Index j = 0; j < population.cols(); ++j) distances.push_back((population.col(j) - candidate).norm());
  return mean_of_k_nearest(std::move(distances), k);
}

/// The evaluations a novelty policy needs before it scores candidates (the Novelty concept's
/// `evaluations`): the loop runs them, every cell from its own stream, and fills NoveltyInput.
enum class NoveltyEvaluations {
  none,                              ///< encodings only (EncodingDistance)
  every_agent_in_every_environment,  ///< NoveltyInput's score matrices (PataEc)
};

/// One evaluation of the score matrices: the population's agent `agent` in environment
/// `environment`, which counts the population first, then the candidates.
struct NoveltyCell {
  std::size_t environment = 0;
  std::size_t agent = 0;
};

/// What a novelty policy is given. `population_scores` (environments × agents) and
/// `candidate_scores` (candidates × agents) are filled only for policies that ask for every agent
/// in every environment; agents are the active then the archived ones.
template <class Encoding>
struct NoveltyInput {
  std::vector<Encoding> population;  ///< active then archived environments
  std::vector<Encoding> candidates;
  Eigen::MatrixXd population_scores;
  Eigen::MatrixXd candidate_scores;
  double mc_lower = 0.0, mc_upper = 0.0;
  int k = 5;

  /// The cells of the score matrices, row by row (population, then candidates): what the loop
  /// evaluates for NoveltyEvaluations::every_agent_in_every_environment.
  std::vector<NoveltyCell> score_cells() const {
    std::vector<NoveltyCell> cells;
    for (std::size_t e = 0; e < population.size() + candidates.size(); ++e)
      for (std::size_t a = 0; a < population.size(); ++a) cells.push_back({e, a});
    return cells;
  }

  /// Fills the score matrices from the scores of `score_cells()`, in that order.
  void set_scores(const std::vector<double>& scores) {
    const Eigen::Index agents = static_cast<Eigen::Index>(population.size());
    population_scores.resize(agents, agents);
    candidate_scores.resize(static_cast<Eigen::Index>(candidates.size()), agents);
    std::size_t k = 0;
    for (Eigen::MatrixXd* block : {&population_scores, &candidate_scores})
      for (Eigen::Index e = 0; e < block->rows(); ++e)
        for (Eigen::Index a = 0; a < agents; ++a) (*block)(e, a) = scores.at(k++);
  }
};

/// Enhanced POET's PATA-EC novelty: each environment characterized by the clipped, centered
/// ranks of every agent's score in it (pata_ec), a candidate's novelty the mean distance to its
/// k nearest such characterizations in the population.
struct PataEc {
  static constexpr const char* name = "pata_ec";
  static constexpr NoveltyEvaluations evaluations = NoveltyEvaluations::every_agent_in_every_environment;

  template <class Encoding>
  std::vector<double> operator()(const NoveltyInput<Encoding>& in) const {
    Eigen::MatrixXd population(in.population_scores.cols(), in.population_scores.rows());
    for (Eigen::Index e = 0; e < in.population_scores.rows(); ++e)
      population.col(e) = pata_ec(in.population_scores.row(e).transpose(), in.mc_lower, in.mc_upper);
    std::vector<double> novelty;
    for (Eigen::Index c = 0; c < in.candidate_scores.rows(); ++c)
      novelty.push_back(k_nearest_novelty(pata_ec(in.candidate_scores.row(c).transpose(), in.mc_lower, in.mc_upper),
                                          population, in.k));
    return novelty;
  }
};

/// Original POET's novelty: distance between encodings (`distance(a, b)` of an
/// EncodingWithDistance).
struct EncodingDistance {
  static constexpr const char* name = "encoding_distance";
  static constexpr NoveltyEvaluations evaluations = NoveltyEvaluations::none;

  template <class Encoding>
  std::vector<double> operator()(const NoveltyInput<Encoding>& in) const {
    // An assertion rather than a constraint: the error then names `distance`, not only the call.
    static_assert(EncodingWithDistance<Encoding>,
                  "EncodingDistance (original POET's novelty) needs the encoding's distance: "
                  "double distance(const Encoding&, const Encoding&), found by argument-dependent lookup");
    std::vector<double> novelty;
    for (const auto& c : in.candidates) {
      std::vector<double> distances;
      for (const auto& p : in.population) distances.push_back(distance(c, p));
      novelty.push_back(mean_of_k_nearest(std::move(distances), in.k));
    }
    return novelty;
  }
};

}  // namespace roel::poet
