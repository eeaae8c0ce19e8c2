#pragma once
/// Paper figure 4: how well the skill dynamics q_φ(s' | s, z) predicts what the walker does.
/// Along each recorded episode of a skill, the one-step prediction ŝ_{t+1} (the mixture mean,
/// the dynamics' point prediction) is compared with the observed s_{t+1} on chosen observation
/// entries (the paper's hull x-velocity, y-velocity and angle); the absolute error is averaged
/// per step t over the skill's episodes, then mean ± SD across skills.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/types.hpp"
#include "roel/eval/skill_rollouts.hpp"

namespace roel::eval {

/// Per-step prediction error over a set of skills, for each observation entry studied.
struct DynamicsErrorCurve {
  std::vector<int> dimensions;            ///< observation entries
  std::vector<std::vector<double>> mean;  ///< [entry][t]: mean over skills of the skill's mean |error|
  std::vector<std::vector<double>> sd;    ///< [entry][t]: SD over skills (0 with one skill)
  std::vector<int> skills_at_step;        ///< [t]: skills that still had an episode running at t
  /// The mean of `mean[entry]` over all steps (one number per entry, for tables).
  double overall(std::size_t entry) const {
    if (mean[entry].empty()) return 0.0;
    double s = 0.0;
    for (double v : mean[entry]) s += v;
    return s / static_cast<double>(mean[entry].size());
  }
};

/// Mean |ŝ_{t+1} − s_{t+1}| per step t over one skill's episodes, per entry: [entry][t].
template <class Dynamics>
std::vector<std::vector<double>> skill_prediction_error(const Dynamics& dynamics, ConstVectorRef skill,
                                                        const SkillEpisodes& episodes,
                                                        const std::vector<int>& dimensions,
                                                        std::vector<int>* episodes_at_step = nullptr) {
  // Where each studied observation entry sits among the dynamics' predicted entries.
  const auto& predicted = dynamics.config().predicted_dimensions;
  std::vector<int> rows;
  for (int d : dimensions) {
    if (predicted.empty()) {
      rows.push_back(d);
      continue;
    }
    const auto it = std::find(predicted.begin(), predicted.end(), d);
    if (it == predicted.end())
      throw Error::invalid("skill_prediction_error", "dimension", d,
                           "an observation entry the skill dynamics predicts");
    rows.push_back(static_cast<int>(it - predicted.begin()));
  }
  std::size_t longest = 0;
  for (const auto& o : episodes.observations) longest = std::max<std::size_t>(longest, o.cols() - 1);
  std::vector<std::vector<double>> sum(dimensions.size(), std::vector<double>(longest, 0.0));
  std::vector<int> count(longest, 0);
  typename Dynamics::Workspace ws;
  for (const Matrix& o : episodes.observations) {
    const Eigen::Index steps = o.cols() - 1;
    if (steps <= 0) continue;
    const Matrix z = skill.replicate(1, steps);
    const Matrix next = dynamics.predict_next(o.leftCols(steps), z, ws);
    for (std::size_t k = 0; k < dimensions.size(); ++k)
      for (Eigen::Index t = 0; t < steps; ++t)
        sum[k][t] += std::abs(static_cast<double>(next(rows[k], t)) - o(dimensions[k], t + 1));
    for (Eigen::Index t = 0; t < steps; ++t) ++count[t];
  }
  for (auto& per_entry : sum)
    for (std::size_t t = 0; t < longest; ++t) per_entry[t] = count[t] > 0 ? per_entry[t] / count[t] : 0.0;
  if (episodes_at_step) *episodes_at_step = count;
  return sum;
}

/// Mean ± SD across skills of their per-step errors; step t averages the skills that had an
/// episode running at t.
inline DynamicsErrorCurve combine_skill_errors(const std::vector<std::vector<std::vector<double>>>& per_skill,
                                               const std::vector<std::vector<int>>& episodes_at_step,
                                               std::vector<int> dimensions) {
  DynamicsErrorCurve c;
  c.dimensions = std::move(dimensions);
  std::size_t longest = 0;
  for (const auto& s : per_skill) longest = std::max(longest, s.empty() ? 0 : s.front().size());
  c.mean.assign(c.dimensions.size(), std::vector<double>(longest, 0.0));
  c.sd.assign(c.dimensions.size(), std::vector<double>(longest, 0.0));
  c.skills_at_step.assign(longest, 0);
  for (std::size_t t = 0; t < longest; ++t) {
    for (std::size_t k = 0; k < c.dimensions.size(); ++k) {
      std::vector<double> values;
      for (std::size_t s = 0; s < per_skill.size(); ++s)
        if (t < episodes_at_step[s].size() && episodes_at_step[s][t] > 0) values.push_back(per_skill[s][k][t]);
      c.skills_at_step[t] = static_cast<int>(values.size());
      if (values.empty()) continue;
      double m = 0.0;
      for (double v : values) m += v;
      m /= static_cast<double>(values.size());
      double ss = 0.0;
      for (double v : values) ss += (v - m) * (v - m);
      c.mean[k][t] = m;
      c.sd[k][t] = values.size() > 1 ? std::sqrt(ss / static_cast<double>(values.size() - 1)) : 0.0;
    }
  }
  return c;
}

}  // namespace roel::eval
