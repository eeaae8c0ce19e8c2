#pragma once
/// The paper's two algorithms as instantiations of the generic loop on BipedalWalker with POET's
/// terrain encoding: ROEL (DADS learner, PATA-EC) and original POET (ES, encoding distance).
#include "roel/dads/learner.hpp"
#include "roel/envs/bipedal_walker.hpp"
#include "roel/exec/threads.hpp"
#include "roel/poet/loop.hpp"
#include "roel/poet/novelty.hpp"
#include "roel/rl/es.hpp"

namespace roel {

/// ROEL (the paper): POET over BipedalWalker with the DADS learner and PATA-EC novelty.
template <class Exec = exec::ThreadExecutor>
using ROEL = poet::POET<envs::BipedalWalker, dads::DadsLearner<envs::BipedalWalker>, poet::PataEc, Exec>;

/// Original POET (Wang et al. 2019): ES on extrinsic return, hand-designed encoding distance.
template <class Exec = exec::ThreadExecutor>
using OriginalPOET = poet::POET<envs::BipedalWalker, rl::EsLearner<envs::BipedalWalker>, poet::EncodingDistance, Exec>;

}  // namespace roel
