#pragma once
/// An environment–agent pair (ea-pair): an environment encoding with its terrain seed, and the
/// agent learning in it, plus the bookkeeping POET needs (recent self-scores for transfer,
/// creation for retirement order, minimal-criterion history for ANNECS). Its checkpoint schema
/// is poet/checkpoint.hpp.
#include <algorithm>
#include <cstdint>
#include <deque>
#include <limits>
#include <utility>
#include <vector>

namespace roel::poet {

template <class Encoding, class Agent>
struct EaPair {
  EaPair(std::uint64_t id_, Encoding encoding_, std::uint64_t terrain_seed_, Agent agent_, int created_iteration_)
      : id(id_),
        encoding(std::move(encoding_)),
        terrain_seed(terrain_seed_),
        agent(std::move(agent_)),
        created_iteration(created_iteration_) {}

  std::uint64_t id = 0;  ///< unique within a run, never reused
  Encoding encoding{};
  std::uint64_t terrain_seed = 0;
  Agent agent;
  int created_iteration = 0;
  std::deque<double> recent_scores;       ///< last self-evaluations, newest last
  bool passed_minimal_criterion = false;  ///< admitted through the MC (the initial pair was not)
  bool solved = false;                    ///< counted in ANNECS

  double score() const {
    return recent_scores.empty() ? -std::numeric_limits<double>::infinity() : recent_scores.back();
  }
  double recent_best() const {
    return recent_scores.empty() ? -std::numeric_limits<double>::infinity()
                                 : *std::max_element(recent_scores.begin(), recent_scores.end());
  }
  void record_score(double score, int window) {
    recent_scores.push_back(score);
    while (static_cast<int>(recent_scores.size()) > window) recent_scores.pop_front();
  }
};

}  // namespace roel::poet
