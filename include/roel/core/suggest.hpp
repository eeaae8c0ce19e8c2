#pragma once
/// closest_name — "did you mean …?" for unknown keys and names: the known name with the
/// smallest edit distance, when it is close enough to be a plausible typo.
#include <algorithm>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace roel {

/// Levenshtein distance (insertions, deletions, substitutions each cost 1).
inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// The known name closest to `name`, if within a third of its length (at least 2 edits), or
/// one that `name` is the tail of (a key written without its section: "iterations" →
/// "poet.iterations").
inline std::optional<std::string> closest_name(std::string_view name, const std::vector<std::string>& known) {
  std::optional<std::string> best;
  std::size_t best_distance = std::max<std::size_t>(2, name.size() / 3) + 1;
  for (const auto& candidate : known) {
    const std::size_t d = edit_distance(name, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  if (best) return best;
  for (const auto& candidate : known)
    if (candidate.size() > name.size() && candidate.ends_with(name) &&
        candidate[candidate.size() - name.size() - 1] == '.')
      return candidate;
  return std::nullopt;
}

/// " (did you mean 'x'?)" or "".
inline std::string did_you_mean(std::string_view name, const std::vector<std::string>& known) {
  const auto best = closest_name(name, known);
  return best ? " (did you mean '" + *best + "'?)" : std::string();
}

}  // namespace roel
