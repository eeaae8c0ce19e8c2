// "Allocates nothing" claims made where the hot-path types are declared, each checked with a
// counter that sees every malloc of the program (tests/support/count_allocations.hpp): the
// MLP's forward and backward on a reused workspace, the normalizer's training and inference,
// the mixture head's log-density, the skill dynamics' log-probability and training step, the
// DADS reward (eq. 3, both ways: all skills enumerated, alternatives sampled), a SAC update, a replay-buffer sample
// into a made batch, and the last-good snapshot's refresh. Each is warmed up once at its batch size first (the buffers
// are sized then), as in training.
//
// Sizes are small on purpose: Eigen's GEMM packs its blocks on the stack up to
// EIGEN_STACK_ALLOCATION_LIMIT and on the heap above (sac.hpp says so); these stay below it, so
// any allocation counted is roel's own.
#include <doctest/doctest.h>

#include <roel/core/numerical_fault.hpp>
#include <roel/dads/dads_reward.hpp>
#include <roel/dads/skill_dynamics.hpp>
#include <roel/dads/skill_prior.hpp>
#include <roel/nn/mixture_gaussian.hpp>
#include <roel/nn/mlp.hpp>
#include <roel/nn/normalizer.hpp>
#include <roel/rl/replay_buffer.hpp>
#include <roel/rl/sac.hpp>

#include "support/count_allocations.hpp"

#ifdef EIGEN_USE_BLAS
extern "C" void openblas_set_num_threads(int);
#endif

using roel::Matrix;
using roel::Rng;
using roel::Vector;
using roel::testing::allocations;

namespace {

Matrix uniform(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = static_cast<float>(rng.uniform(-1.0, 1.0));
  return m;
}

/// A small skill dynamics: 6-dimensional observations, 4 skills, hidden (32, 32), batches of 16.
roel::dads::SkillDynamicsConfig small_dynamics_config(roel::nn::MixtureVariance variance) {
  roel::dads::SkillDynamicsConfig config;
  config.observation_dim = 6;
  config.skill_dim = 4;
  config.hidden = {32, 32};
  config.batch_size = 16;
  config.variance = variance;
  return config;
}

/// Allocations made by `f`, called once after a warm-up call.
template <class F>
long allocations_after_warm_up(F&& f) {
  f();
  const long before = allocations.load();
  f();
  return allocations.load() - before;
}

}  // namespace

TEST_CASE("the counter sees malloc, operator new and Eigen's buffers") {
  // The oracle itself: if it missed these, every zero below would mean nothing.
  long before = allocations.load();
  { const std::vector<int> v(8); }
  CHECK(allocations.load() > before);
  if constexpr (roel::testing::counts_malloc) {  // under ASan only operator new is counted
    before = allocations.load();
    { const Matrix m = Matrix::Zero(40, 40); }
    CHECK(allocations.load() > before);
    before = allocations.load();
    void* volatile p = std::malloc(24);  // volatile: the compiler may not elide the pair
    std::free(p);
    CHECK(allocations.load() == before + 1);
  }
}

TEST_CASE("an MLP forward and backward on a reused workspace allocate nothing") {
  Rng rng(1);
  const roel::nn::Mlp<float> net({.inputs = 12, .hidden = {32, 32}, .outputs = 6}, roel::nn::Init::he_uniform, rng);
  const Matrix x = uniform(12, 16, rng), upstream = uniform(6, 16, rng);
  roel::nn::Mlp<float>::Workspace ws;
  Vector gradient(net.parameter_count());
  CHECK(allocations_after_warm_up([&] {
          net.forward(x, ws);
          net.backward(upstream, ws, &gradient, /*input_gradient=*/true);
        }) == 0);
  // A new batch size resizes the buffers once: the counter does see that (Eigen's buffers come
  // from malloc, counted outside ASan only).
  const Matrix wider = uniform(12, 24, rng);
  const long before = allocations.load();
  net.forward(wider, ws);
  if constexpr (roel::testing::counts_malloc) CHECK(allocations.load() > before);
}

TEST_CASE("a normalizer trains and normalizes without allocating after the first call") {
  Rng rng(2);
  roel::nn::Normalizer<float> normalizer(5);
  const Matrix batch = uniform(5, 32, rng);
  Matrix out(5, 32);
  CHECK(allocations_after_warm_up([&] {
          normalizer.update(batch);
          normalizer.apply(batch, out);
          normalizer.denormalize(out, out);
        }) == 0);
}

TEST_CASE("the mixture head's log-density reuses its scratch") {
  Rng rng(3);
  for (auto variance : {roel::nn::MixtureVariance::fixed_unit, roel::nn::MixtureVariance::learned}) {
    CAPTURE(static_cast<int>(variance));
    const roel::nn::MixtureGaussianHead<float> head(4, 3, variance);
    const Matrix logits = uniform(head.output_size(), 20, rng), targets = uniform(3, 20, rng);
    roel::nn::MixtureGaussianHead<float>::Scratch scratch;
    Vector out(20);
    CHECK(allocations_after_warm_up([&] { head.log_prob(logits, targets, out, scratch); }) == 0);
  }
}

TEST_CASE("the skill dynamics' log-probability on a workspace, and its training step, allocate nothing") {
  for (auto variance : {roel::nn::MixtureVariance::fixed_unit, roel::nn::MixtureVariance::learned}) {
    CAPTURE(static_cast<int>(variance));
    Rng rng(4);
    roel::dads::SkillDynamics<float> dynamics(small_dynamics_config(variance), rng);
    const Matrix s = uniform(6, 16, rng), s_next = uniform(6, 16, rng), z = uniform(4, 16, rng);
    roel::dads::SkillDynamics<float>::Workspace ws;
    Vector out(16);
    CHECK(allocations_after_warm_up([&] { dynamics.log_prob(s, s_next, z, out, ws); }) == 0);
    CHECK(allocations_after_warm_up([&] { dynamics.train_step(s, s_next, z); }) == 0);
  }
}

TEST_CASE("the DADS reward on a reused workspace allocates nothing, skills enumerated or sampled") {
  Rng rng(8);
  const roel::dads::SkillDynamics<float> dynamics(small_dynamics_config(roel::nn::MixtureVariance::learned), rng);
  // 11 alternatives × 24 transitions make GEMMs large enough for OpenBLAS to thread, and its
  // threaded GEMM mallocs its own buffers at every call. roel's executors run it on one thread
  // (exec::ThreadExecutor, exec::MpiExecutor), as here.
#ifdef EIGEN_USE_BLAS
  openblas_set_num_threads(1);
#endif
  const Matrix s = uniform(6, 24, rng), s_next = uniform(6, 24, rng);
  Matrix z = Matrix::Zero(4, 24);
  for (Eigen::Index i = 0; i < z.cols(); ++i) z(i % 4, i) = 1.0f;  // one-hot skills
  const roel::dads::DiscreteUniformPrior prior(4);
  roel::dads::DadsRewardWorkspace<float> ws;
  Vector r(24);
  CHECK(allocations_after_warm_up([&] { roel::dads::dads_reward(dynamics, s, s_next, z, r, ws); }) == 0);
  CHECK(allocations_after_warm_up([&] {
          roel::dads::dads_reward(dynamics, prior, s, s_next, z, /*alternative_count=*/10, rng, r, ws);
        }) == 0);
  CHECK(r.allFinite());
}

TEST_CASE("a SAC update at a fixed batch size, on a batch sampled from the replay buffer, allocates nothing") {
  roel::rl::SacConfig config;
  config.actor_hidden = {32, 32};
  config.critic_hidden = {32, 32};
  config.batch_size = 16;
  config.learn_alpha = true;
  Rng init(5), rng(6);
  roel::rl::Sac<> sac(3, 2, 1, config, init);
  roel::rl::ReplayBuffer buffer(100, 3, 2, 1);
  for (int t = 0; t < 100; ++t)
    buffer.add(uniform(3, 1, rng).col(0), uniform(2, 1, rng).col(0), uniform(1, 1, rng).col(0),
               static_cast<float>(rng.uniform()), uniform(3, 1, rng).col(0), t % 17 == 0);
  auto batch = buffer.make_batch(16);
  CHECK(allocations_after_warm_up([&] {
          buffer.sample(rng, batch);
          sac.update(batch);
        }) == 0);
}

TEST_CASE("refreshing the last good state keeps its buffers") {
  Rng init(7);
  roel::rl::SacConfig config;
  config.actor_hidden = {32, 32};
  config.critic_hidden = {32, 32};
  roel::rl::Sac<> sac(3, 2, 1, config, init);
  roel::LastGood<roel::rl::Sac<>::TrainingState> good;
  CHECK(allocations_after_warm_up([&] { sac.save_training_state(good.store()); }) == 0);
  CHECK(good.present());
}
