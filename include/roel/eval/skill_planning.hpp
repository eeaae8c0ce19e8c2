#pragma once
/// Planning with skill dynamics — DADS §6 (Sharma et al. 2020), `eval_mppi` in the reference:
/// model-predictive control over skills. From the current observation, sample candidate
/// sequences of `planning_horizon` skills, each held for `primitive_horizon` steps; roll the
/// learned skill dynamics q(Δs | s, z) forward through each (its mean prediction, step by
/// step) and score it by a task reward on the predicted states; refine the sampling
/// distribution towards the MPPI-weighted candidates (weights exp(γ (R − max R))); execute the
/// first skill of the refined plan for `primitive_horizon` steps in the real environment; replan.
///
/// The reference plans over continuous skills with a Gaussian per plan step. The paper's skills
/// are D one-hot vectors (a uniform discrete prior), so here each plan step has a categorical
/// distribution over the D skills: candidates draw from it, the MPPI update sets it to the
/// weighted frequency of each skill (mixed with `exploration` of the uniform, so no skill is
/// ruled out for good), and the executed skill is its most probable one. After execution the
/// plan shifts by one step and a uniform step joins its end, as the reference's pop/append.
///
/// Rolled forward many steps, a learned model drifts out of the states it was trained on and its
/// predictions grow without bound (a walker's predicted speed reaches many times what any skill
/// ran). `bound_states(low, high)` keeps every predicted state inside a box — the command uses
/// the dynamics' input statistics, mean ± `state_clip` σ — an addition of roel's (the reference
/// plans in x-y alone, with the x-y prior); none by default in the library.
///
/// A task is a callable `reward(s, s_next, r)`: per column of the predicted states s → s_next
/// (observation_dim × candidates), the reward of that predicted step into r (candidates).
#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/settings.hpp"
#include "roel/core/types.hpp"

namespace roel::eval {

/// The planner's sizes; defaults from the reference's eval_mppi (one skill ahead held 10 steps,
/// 50 candidates, 10 refinements, γ = 10). On the walker they went further than 2 skills of 25
/// steps in 5 of the 6 cases of docs/results.md ("Planning with the skill dynamics").
struct SkillPlannerConfig {
  int planning_horizon = 1;    ///< H_P: skills planned ahead (reference: 1)
  int primitive_horizon = 10;  ///< H_Z: environment steps each skill is held (reference: 10)
  int candidates = 50;         ///< skill sequences sampled per refinement (reference: 50)
  int refine_steps = 10;       ///< refinements of the plan before it is executed (reference: 10)
  double mppi_gamma = 10.0;    ///< γ of the MPPI weights (reference: 10)
  double exploration = 0.05;   ///< share of the uniform mixed into every refined step distribution
  double state_clip = 3.0;  ///< σ of the training states a predicted state may stray (0: unbounded; see bound_states)

  void validate(const std::string& where = "SkillPlannerConfig") const {
    if (planning_horizon < 1) throw Error::invalid(where, "planning_horizon", planning_horizon, "at least 1 skill");
    if (primitive_horizon < 1) throw Error::invalid(where, "primitive_horizon", primitive_horizon, "at least 1 step");
    if (candidates < 1) throw Error::invalid(where, "candidates", candidates, "at least 1 sequence");
    if (refine_steps < 1) throw Error::invalid(where, "refine_steps", refine_steps, "at least 1 refinement");
    if (!(mppi_gamma >= 0.0 && std::isfinite(mppi_gamma)))
      throw Error::invalid(where, "mppi_gamma", mppi_gamma, "a finite value >= 0");
    if (!(exploration >= 0.0 && exploration <= 1.0))
      throw Error::invalid(where, "exploration", exploration, "a share in [0, 1]");
    if (!(state_clip >= 0.0 && std::isfinite(state_clip)))
      throw Error::invalid(where, "state_clip", state_clip,
                           "0 (unbounded) or a positive number of standard deviations");
  }
  /// The settings as a table, f(key, &SkillPlannerConfig::member, help): the JSON below and
  /// the command's --planner.* options both come from it.
  template <class F>
  static void for_each_setting(F&& f) {
    f("planning_horizon", &SkillPlannerConfig::planning_horizon, "skills planned ahead (H_P)");
    f("primitive_horizon", &SkillPlannerConfig::primitive_horizon, "steps each skill is held (H_Z)");
    f("candidates", &SkillPlannerConfig::candidates, "skill sequences per refinement (reference: 50)");
    f("refine_steps", &SkillPlannerConfig::refine_steps, "refinements per replan (reference: 10)");
    f("mppi_gamma", &SkillPlannerConfig::mppi_gamma, "MPPI weight sharpness gamma (reference: 10)");
    f("exploration", &SkillPlannerConfig::exploration, "uniform share mixed into each refined step");
    f("state_clip", &SkillPlannerConfig::state_clip,
      "keep predicted states within this many sigma of the dynamics' training states (0: unbounded)");
  }
  nlohmann::json to_json() const { return settings_to_json(*this); }
};

/// The MPPI planner over one-hot skills for one episode (it keeps the plan between replans).
template <PlanningDynamics Dynamics>
class SkillPlanner {
 public:
  SkillPlanner(const Dynamics& dynamics, SkillPlannerConfig config)
      : dynamics_(&dynamics), config_((config.validate(), config)), skills_(dynamics.config().skill_dim) {
    if (skills_ < 1) throw Error::invalid("SkillPlanner", "skill_dim", skills_, "at least 1 skill");
    observation_dim_ = dynamics.config().observation_dim;
    predicted_ = dynamics.config().predicted_dimensions;
    if (predicted_.empty())
      for (int i = 0; i < dynamics.config().observation_dim; ++i) predicted_.push_back(i);
    reset();
  }

  /// Keeps predicted states inside [low, high] per observation entry (observation_dim each).
  void bound_states(Vector low, Vector high) {
    if (low.size() != observation_dim_ || high.size() != observation_dim_ || !(low.array() <= high.array()).all())
      throw Error::invalid("SkillPlanner::bound_states", "bounds", low.size(),
                           "low <= high, " + std::to_string(observation_dim_) + " entries each");
    low_ = std::move(low);
    high_ = std::move(high);
  }

  /// Forgets the plan (a new episode): every step's distribution uniform.
  void reset() { plan_.assign(static_cast<std::size_t>(config_.planning_horizon), uniform()); }

  /// Refines the plan from `observation` with `task` and returns the skill to execute now; then
  /// shifts the plan (call once per primitive_horizon steps). `predicted_return`, when given,
  /// receives the predicted task return of the best candidate of the last refinement.
  template <class Task>
  int plan(ConstVectorRef observation, Task&& task, Rng& rng, double* predicted_return = nullptr) {
    const int c = config_.candidates, h = config_.planning_horizon;
    std::vector<int> sequences(static_cast<std::size_t>(c * h));
    Vector returns(c);
    for (int refinement = 0; refinement < config_.refine_steps; ++refinement) {
      for (int i = 0; i < c; ++i)
        for (int step = 0; step < h; ++step) sequences[i * h + step] = draw(plan_[step], rng);
      predicted_returns(observation, sequences, task, returns);
      // MPPI: weights exp(γ (R − max R)), each step's distribution the weighted skill frequency.
      const float best = returns.maxCoeff();
      Eigen::VectorXd weights = ((returns.array() - best).cast<double>() * config_.mppi_gamma).exp().matrix();
      weights /= weights.sum();
      for (int step = 0; step < h; ++step) {
        std::vector<double> p(static_cast<std::size_t>(skills_), config_.exploration / skills_);
        for (int i = 0; i < c; ++i) p[sequences[i * h + step]] += (1.0 - config_.exploration) * weights[i];
        plan_[step] = std::move(p);
      }
    }
    if (predicted_return) *predicted_return = returns.maxCoeff();
    const int chosen = static_cast<int>(std::max_element(plan_[0].begin(), plan_[0].end()) - plan_[0].begin());
    plan_.erase(plan_.begin());
    plan_.push_back(uniform());
    return chosen;
  }

  /// The predicted task return of each candidate: row-major `sequences` (candidates × H_P skill
  /// indices), each skill held primitive_horizon steps, from `observation` (one batched
  /// prediction per step over all candidates).
  template <class Task>
  void predicted_returns(ConstVectorRef observation, const std::vector<int>& sequences, Task&& task,
                         Vector& returns) const {
    const int h = config_.planning_horizon;
    const auto c = static_cast<Eigen::Index>(sequences.size() / static_cast<std::size_t>(h));
    Matrix state = observation.replicate(1, c), next(state.rows(), c), z = Matrix::Zero(skills_, c);
    Vector reward(c);
    returns = Vector::Zero(c);
    for (int step = 0; step < h; ++step) {
      z.setZero();
      for (Eigen::Index i = 0; i < c; ++i) z(sequences[i * h + step], i) = 1.0f;
      for (int t = 0; t < config_.primitive_horizon; ++t) {
        const Matrix predicted = dynamics_->predict_next(state, z);
        next = state;  // entries the dynamics does not predict are held
        for (std::size_t d = 0; d < predicted_.size(); ++d)
          next.row(predicted_[d]) = predicted.row(static_cast<Eigen::Index>(d));
        if (low_.size() > 0) next = next.cwiseMax(low_.replicate(1, c)).cwiseMin(high_.replicate(1, c));
        task(state, next, reward);
        returns += reward;
        state.swap(next);
      }
    }
  }

  const SkillPlannerConfig& config() const noexcept { return config_; }

 private:
  std::vector<double> uniform() const { return std::vector<double>(static_cast<std::size_t>(skills_), 1.0 / skills_); }

  static int draw(const std::vector<double>& p, Rng& rng) {
    double u = rng.uniform(0.0, 1.0);
    for (std::size_t k = 0; k + 1 < p.size(); ++k) {
      if (u < p[k]) return static_cast<int>(k);
      u -= p[k];
    }
    return static_cast<int>(p.size()) - 1;
  }

  const Dynamics* dynamics_;
  SkillPlannerConfig config_;
  int skills_;
  int observation_dim_ = 0;
  Vector low_, high_;  ///< state bounds of the rollouts (empty: none)
  std::vector<int> predicted_;
  std::vector<std::vector<double>> plan_;  ///< per plan step, the distribution over skills
};

}  // namespace roel::eval
