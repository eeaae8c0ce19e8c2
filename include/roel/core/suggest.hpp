#pragma once
/// "did you mean ...?" for unknown configuration keys: the known key nearest in edit distance,
/// when it is near enough to be a typo (at most a third of the key's letters differ).
#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

namespace roel {

/// Levenshtein distance (insertions, deletions, substitutions), case-sensitive.
inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// " (did you mean 'capacity'?)" for key "capcity", or "" when no known key is close.
inline std::string did_you_mean(std::string_view key, const std::vector<std::string>& known) {
  const std::string* best = nullptr;
  std::size_t best_distance = 0;
  for (const auto& candidate : known) {
    const std::size_t d = edit_distance(key, candidate);
    if (best == nullptr || d < best_distance) {
      best = &candidate;
      best_distance = d;
    }
  }
  if (best == nullptr || best_distance == 0 || best_distance > std::max<std::size_t>(1, key.size() / 3)) return "";
  return " (did you mean '" + *best + "'?)";
}

}  // namespace roel
