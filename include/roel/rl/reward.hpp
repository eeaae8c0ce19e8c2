#pragma once
/// The reward SAC optimizes, as a policy class: SAC is written once and takes it as a template
/// parameter. `ExtrinsicReward` passes the environment's reward through (plain RL, original
/// POET's objective); `DadsReward` (the DADS issue) relabels every sampled batch with the
/// intrinsic reward of DADS eq. 3, computed from the current skill dynamics.
#include <concepts>
#include <string>

#include <Eigen/Core>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/types.hpp"
#include "roel/rl/replay_buffer.hpp"

namespace roel::rl {

/// The environment's own reward: the stored extrinsic reward, unchanged.
struct ExtrinsicReward {
  void relabel(const TransitionBatch& batch, Eigen::Ref<Vector> rewards) const {
    if (rewards.size() != batch.rewards.size())
      throw Error::invalid("ExtrinsicReward::relabel", "rewards size", rewards.size(),
                           "the batch size " + std::to_string(batch.size()));
    rewards = batch.rewards;
  }
};

static_assert(Reward<ExtrinsicReward>);  // concepts.hpp

}  // namespace roel::rl
