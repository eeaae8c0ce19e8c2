#pragma once
/// Using learned skills (the paper's point that skills can be "extracted and utilized to solve
/// a variety of tasks"): choose the skill that explains a demonstration best, or the one with
/// the best extrinsic return on a target terrain; then optionally fine-tune it with SAC on the
/// extrinsic reward, starting from the skill's policy.
#include <algorithm>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/types.hpp"
#include "roel/eval/skill_rollouts.hpp"
#include "roel/rl/sac_learner.hpp"

namespace roel::eval {

/// log q_φ(demonstration | z) = Σ_t log q_φ(s_{t+1} − s_t | s_t, z) for every one-hot skill z
/// of a `skill_count` prior. `observations` is observation_dim × (T + 1).
template <class Dynamics>
std::vector<double> demonstration_log_likelihoods(const Dynamics& dynamics, int skill_count,
                                                  const Eigen::Ref<const Matrix>& observations) {
  if (observations.rows() != dynamics.observation_dim())
    throw Error::invalid("demonstration", "observation width", observations.rows(),
                         std::to_string(dynamics.observation_dim()) + " entries per step");
  if (observations.cols() < 2)
    throw Error::invalid("demonstration", "steps", observations.cols(), "at least 2 observations");
  const Eigen::Index n = observations.cols() - 1;
  std::vector<double> out;
  typename Dynamics::Workspace ws;
  VectorT<float> log_q(n);
  for (int k = 0; k < skill_count; ++k) {
    const Matrix z = one_hot_skill(k, skill_count).replicate(1, n);
    dynamics.log_prob(observations.leftCols(n), observations.rightCols(n), z, log_q, ws);
    out.push_back(log_q.cast<double>().sum());
  }
  return out;
}

/// The index of the largest value (the first among equals).
inline int best_index(const std::vector<double>& values) {
  if (values.empty()) throw Error("best_index: no values");
  return static_cast<int>(std::max_element(values.begin(), values.end()) - values.begin());
}

/// A demonstration as CSV: one observation per line, `width` comma-separated numbers; lines
/// starting with '#' are comments. Refuses other widths, non-numbers and fewer than 2 lines.
inline Matrix read_demonstration_csv(const std::string& path, int width) {
  std::ifstream in(path);
  if (!in.good()) throw Error::invalid("--demo", "demo", path, "a readable CSV file of observations");
  std::vector<float> values;
  std::string line;
  int rows = 0, line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    std::stringstream cells(line);
    std::string cell;
    int count = 0;
    while (std::getline(cells, cell, ',')) {
      try {
        std::size_t used = 0;
        const float v = std::stof(cell, &used);
        if (cell.find_first_not_of(" \t\r", used) != std::string::npos) throw std::invalid_argument(cell);
        if (!std::isfinite(v)) throw std::invalid_argument(cell);
        values.push_back(v);
      } catch (const std::exception&) {
        throw Error::invalid(path + ":" + std::to_string(line_number), "column " + std::to_string(count + 1), cell,
                             "a finite number");
      }
      ++count;
    }
    if (count != width)
      throw Error::invalid(path + ":" + std::to_string(line_number), "width", count,
                           std::to_string(width) + " numbers per line (one observation)");
    ++rows;
  }
  if (rows < 2) throw Error::invalid(path, "lines", rows, "at least 2 observations");
  return Eigen::Map<const Matrix>(values.data(), width, rows);
}

/// Writes observations (observation_dim × T) as CSV, one observation per line.
inline std::string demonstration_csv(const Eigen::Ref<const Matrix>& observations) {
  std::ostringstream out;
  out.precision(9);
  out << "# one observation per line, " << observations.rows() << " entries\n";
  for (Eigen::Index t = 0; t < observations.cols(); ++t) {
    for (Eigen::Index i = 0; i < observations.rows(); ++i) out << (i ? "," : "") << observations(i, t);
    out << '\n';
  }
  return out.str();
}

/// A skill source that always gives one fixed skill: SAC fine-tuning of a chosen skill.
struct FixedSkill {
  Vector skill;
  int skill_dim() const { return static_cast<int>(skill.size()); }
  void sample(Rng&, Eigen::Ref<Vector> out) const { out = skill; }
};

/// SAC on the extrinsic reward, starting from a skill's policy: the actor is the skill-
/// conditioned actor of `source` with z fixed to `skill`; the critics start fresh (the source's
/// critics estimate the intrinsic return, not this one). No random warm-up: acting starts from
/// the skill's behaviour. `config.sac` is the fine-tuning's SAC (`roel select`: the source's
/// own; `roel sac`: the scratch baseline's); its actor widths must be the source's.
template <class Env, class SourceSac>
rl::SacLearner<Env, rl::ExtrinsicReward, FixedSkill> fine_tuning_learner(const SourceSac& source, Vector skill,
                                                                         rl::SacLearnerConfig config, Rng& init) {
  if (config.sac.actor_hidden != source.config().actor_hidden) {
    auto widths = [](const std::vector<int>& w) {
      std::string out;
      for (int x : w) out += (out.empty() ? "" : " ") + std::to_string(x);
      return out;
    };
    throw Error::invalid(
        "fine_tuning_learner", "actor_hidden", widths(config.sac.actor_hidden),
        "the skill's actor widths " + widths(source.config().actor_hidden) + " (its policy is copied)");
  }
  config.warmup_steps = 0;
  rl::SacLearner<Env, rl::ExtrinsicReward, FixedSkill> learner(config, init, rl::ExtrinsicReward{},
                                                               FixedSkill{std::move(skill)});
  learner.sac().actor() = source.actor();
  return learner;
}

}  // namespace roel::eval
