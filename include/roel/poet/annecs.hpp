#pragma once
/// ANNECS (Enhanced POET §4.1): the accumulated number of novel environments created and solved.
/// An environment counts once, when its own agent first scores at or above the reproduction
/// threshold after it was admitted through the minimal criterion (the initial environment was
/// not: it never counts).
#include <cstddef>
#include <vector>

namespace roel::poet {

/// What ANNECS needs to know of an active pair.
struct AnnecsEntry {
  bool passed_minimal_criterion = false;
  bool solved = false;  ///< already counted
  double score = 0.0;   ///< its latest self-score
};

/// The pairs (indices into `active`) that ANNECS counts now: admitted through the MC, not yet
/// counted, scoring at or above the reproduction threshold. ANNECS grows by their number.
inline std::vector<std::size_t> annecs_increments(const std::vector<AnnecsEntry>& active,
                                                  double reproduction_threshold) {
  std::vector<std::size_t> solved;
  for (std::size_t i = 0; i < active.size(); ++i)
    if (active[i].passed_minimal_criterion && !active[i].solved && active[i].score >= reproduction_threshold)
      solved.push_back(i);
  return solved;
}

}  // namespace roel::poet
