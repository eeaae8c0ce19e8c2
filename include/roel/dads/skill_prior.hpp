#pragma once
/// Skill priors p(z) for DADS: where skills come from at an episode's start, and where the L
/// alternative skills of the intrinsic reward (eq. 3) come from.
///
/// The paper (A.1) uses a discrete uniform prior over D = 20 one-hot skills, drawn only at the
/// start of an episode; the DADS reference also offers a continuous uniform prior on [−1, 1]^d
/// with L = 100 alternatives. Skills are columns of a skill matrix (skill_dim × n), as every
/// batch in roel.
#include <concepts>
#include <cstdint>

#include <Eigen/Core>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"

namespace roel::dads {

/// When a skill is redrawn inside an episode. Both off by default: the paper resamples z only
/// at the beginning of an episode. The episode start itself is the caller's reset, not this.
struct SkillResampling {
  double probability = 0.0;  ///< chance per step of a fresh skill (0 = off)
  int interval_steps = 0;    ///< a fresh skill every interval_steps steps (0 = off)

  void validate() const {
    if (!(probability >= 0.0 && probability <= 1.0))
      throw Error::invalid("SkillResampling", "probability", probability, "a value in [0, 1]");
    if (interval_steps < 0)
      throw Error::invalid("SkillResampling", "interval_steps", interval_steps, "0 (off) or a positive step count");
  }

  bool enabled() const noexcept { return probability > 0.0 || interval_steps > 0; }

  /// Whether to draw a new skill before the step with 0-based index `episode_step` (> 0).
  /// Draws from `rng` only when `probability > 0`, so a run without resampling consumes the
  /// same random numbers as one that never heard of it.
  bool resample_now(std::int64_t episode_step, Rng& rng) const {
    if (episode_step <= 0) return false;
    if (interval_steps > 0 && episode_step % interval_steps == 0) return true;
    if (probability > 0.0) return rng.uniform() < probability;
    return false;
  }
};

namespace detail {
/// Eigen's idiom for writing into a block passed as a temporary.
template <class Derived>
Eigen::MatrixBase<Derived>& writable(const Eigen::MatrixBase<Derived>& m) {
  return const_cast<Eigen::MatrixBase<Derived>&>(m);
}
}  // namespace detail

/// Uniform over D one-hot skills, p(z) = 1/D. `enumerable`: the reward can marginalize over
/// every skill exactly instead of sampling (the reference's choice when no sample count is set).
class DiscreteUniformPrior {
 public:
  static constexpr bool enumerable = true;

  explicit DiscreteUniformPrior(int skill_count = 20, SkillResampling resampling = {})
      : skill_count_(skill_count), resampling_(resampling) {
    if (skill_count < 2) throw Error::invalid("DiscreteUniformPrior", "skill_count", skill_count, "at least 2 skills");
    resampling_.validate();
  }

  int skill_dim() const noexcept { return skill_count_; }
  int skill_count() const noexcept { return skill_count_; }
  const SkillResampling& resampling() const noexcept { return resampling_; }
  /// Whether to redraw the skill at this step of an episode (ResamplingSkillSource).
  bool resample_now(std::int64_t episode_step, Rng& rng) const { return resampling_.resample_now(episode_step, rng); }

  /// Fills every column of `skills` (skill_dim × n) with a one-hot skill, column by column.
  template <class Derived>
  void sample(Rng& rng, const Eigen::MatrixBase<Derived>& skills) const {
    auto& out = detail::writable(skills);
    if (out.rows() != skill_count_)
      throw Error::invalid("DiscreteUniformPrior::sample", "skill rows", out.rows(),
                           std::to_string(skill_count_) + " (the skill count)");
    out.setZero();
    for (Eigen::Index j = 0; j < out.cols(); ++j)
      out(rng.integer(0, skill_count_ - 1), j) = typename Derived::Scalar(1);
  }
  /// n fresh skills (skill_dim × n) in float, or in `Scalar` with sample_as.
  Matrix sample(Rng& rng, Eigen::Index n) const { return sample_as<float>(rng, n); }
  template <class Scalar>
  MatrixT<Scalar> sample_as(Rng& rng, Eigen::Index n) const {
    MatrixT<Scalar> skills(skill_count_, n);
    sample(rng, skills);
    return skills;
  }

  /// Every skill once: the D × D identity, column k = skill k.
  template <class Scalar = float>
  MatrixT<Scalar> enumerate() const {
    return MatrixT<Scalar>::Identity(skill_count_, skill_count_);
  }

  /// The index of a one-hot skill (the largest entry, so it also reads soft skills).
  template <class Derived>
  static int skill_index(const Eigen::MatrixBase<Derived>& skill) {
    Eigen::Index index = 0;
    skill.maxCoeff(&index);
    return static_cast<int>(index);
  }

 private:
  int skill_count_;
  SkillResampling resampling_;
};

/// Uniform on [−1, 1]^d: the DADS reference's continuous prior. Not enumerable: the reward
/// samples L alternatives (L = 100 in the reference).
class ContinuousUniformPrior {
 public:
  static constexpr bool enumerable = false;

  explicit ContinuousUniformPrior(int skill_dim = 2, SkillResampling resampling = {})
      : skill_dim_(skill_dim), resampling_(resampling) {
    if (skill_dim < 1) throw Error::invalid("ContinuousUniformPrior", "skill_dim", skill_dim, "at least 1");
    resampling_.validate();
  }

  int skill_dim() const noexcept { return skill_dim_; }
  const SkillResampling& resampling() const noexcept { return resampling_; }
  /// Whether to redraw the skill at this step of an episode (ResamplingSkillSource).
  bool resample_now(std::int64_t episode_step, Rng& rng) const { return resampling_.resample_now(episode_step, rng); }

  /// Fills `skills` (skill_dim × n) column by column with U(−1, 1) entries.
  template <class Derived>
  void sample(Rng& rng, const Eigen::MatrixBase<Derived>& skills) const {
    auto& out = detail::writable(skills);
    if (out.rows() != skill_dim_)
      throw Error::invalid("ContinuousUniformPrior::sample", "skill rows", out.rows(),
                           std::to_string(skill_dim_) + " (the skill dimension)");
    for (Eigen::Index j = 0; j < out.cols(); ++j)
      for (Eigen::Index i = 0; i < out.rows(); ++i)
        out(i, j) = static_cast<typename Derived::Scalar>(rng.uniform(-1.0, 1.0));
  }
  /// n fresh skills (skill_dim × n) in float, or in `Scalar` with sample_as.
  Matrix sample(Rng& rng, Eigen::Index n) const { return sample_as<float>(rng, n); }
  template <class Scalar>
  MatrixT<Scalar> sample_as(Rng& rng, Eigen::Index n) const {
    MatrixT<Scalar> skills(skill_dim_, n);
    sample(rng, skills);
    return skills;
  }

 private:
  int skill_dim_;
  SkillResampling resampling_;
};

static_assert(SkillPrior<DiscreteUniformPrior>);  // concepts.hpp
static_assert(SkillPrior<ContinuousUniformPrior>);

}  // namespace roel::dads
