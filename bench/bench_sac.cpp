// SAC: one full update (critics, actor, α, targets) at the paper's size — actor and twin
// critics (512, 512), batch 256, 24-d observation + 20-d skill, 4-d action — beside the sgemm
// peak of the same run, and the wall time to train Pendulum swing-up to a mean return above
// −200 (the RLtools anchor: about 2–2.6 s).
// Counters: GFLOP/s on the multiply-adds the update must do (2 FLOPs each, counted below).
#include <benchmark/benchmark.h>

#include "sgemm_peak.hpp"

#include <chrono>
#include <ctime>

#include <roel/envs/pendulum.hpp>
#include <roel/rl/sac.hpp>
#include <roel/rl/sac_learner.hpp>

namespace {

using roel_bench::set_gflops;
using roel_bench::sgemm_eigen;
#ifdef ROEL_BENCH_BLAS
using roel_bench::sgemm_openblas;
#endif

using roel::Matrix;

/// CPU seconds of this thread: on a shared machine the wall time includes other jobs' time.
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

constexpr int observation_dim = 24, skill_dim = 20, action_dim = 4, batch = 256;

/// FLOPs of one forward pass of a dense stack over `n` columns: 2·n·Σ in·out.
double forward_flops(const roel::nn::Mlp<float>& net, int n) {
  double macs = 0.0;
  for (int l = 0; l < net.layer_count(); ++l) macs += double(net.weight(l).rows()) * double(net.weight(l).cols());
  return 2.0 * n * macs;
}
double first_layer_flops(const roel::nn::Mlp<float>& net, int n) {
  return 2.0 * n * double(net.weight(0).rows()) * double(net.weight(0).cols());
}

/// The GEMM work of one update, as roel does it (and as the PyTorch reference does it, with
/// the critics' parameters frozen in the actor step):
///   TD target:   actor forward on s' + 2 target-critic forwards            F_a + 2F_c
///   critic step: 2 forwards + 2 backwards with weight gradients, no
///                input gradient (2F − first layer's input product)        2F_c + 2(2F_c − F_c0)
///   actor step:  actor forward + 2 critic forwards + 2 critic backwards
///                for the action gradient only (F − F_c0 + the action
///                columns of the first layer, F_c0·A/in) + actor backward  F_a + 2F_c + 2(F_c − F_c0 + F_c0·A/in) +
///                (2F_a − F_a0)
/// = 4F_a − F_a0 + 12F_c − 4F_c0 + 2F_c0·A/in ≈ 2.30 GFLOP at this size.
double update_flops(const roel::rl::Sac<>& sac, int n) {
  const double fa = forward_flops(sac.actor(), n), fa0 = first_layer_flops(sac.actor(), n);
  const double fc = forward_flops(sac.critic1(), n), fc0 = first_layer_flops(sac.critic1(), n);
  const double action_share = double(sac.action_dim()) / double(sac.critic1().inputs());
  return 4 * fa - fa0 + 12 * fc - 4 * fc0 + 2 * fc0 * action_share;
}

roel::rl::TransitionBatch random_batch(roel::Rng& rng) {
  roel::rl::TransitionBatch b(observation_dim, skill_dim, action_dim, batch);
  for (auto* m : {&b.observations, &b.actions, &b.next_observations})
    for (Eigen::Index i = 0; i < m->size(); ++i) (*m)(i) = float(rng.uniform(-1, 1));
  b.skills.setZero();
  for (int j = 0; j < batch; ++j) {
    b.skills(static_cast<int>(rng.integer(0, skill_dim - 1)), j) = 1.0f;  // one-hot, as DADS
    b.rewards[j] = float(rng.uniform(-1, 1));
    b.terminated[j] = 0.0f;
  }
  return b;
}

/// One SAC update: relabel (extrinsic), TD targets, critic step, actor step, α step, Polyak.
void update(benchmark::State& state, roel::nn::Precision precision) {
  roel::rl::SacConfig config;  // the paper's: (512, 512), batch 256
  config.learn_alpha = true;   // include the α step, as DADS' TF-Agents SAC does
  config.precision = precision;
  roel::Rng rng(1), data_rng(2);
  roel::rl::Sac<> sac(observation_dim, skill_dim, action_dim, config, rng);
  const auto data = random_batch(data_rng);
  sac.update(data);  // first update sizes every buffer
  for (auto _ : state) {
    const auto stats = sac.update(data);
    benchmark::DoNotOptimize(stats.critic_loss);
  }
  set_gflops(state, update_flops(sac, batch));
  state.counters["GFLOP/update"] = update_flops(sac, batch) * 1e-9;
}
void sac_update(benchmark::State& state) { update(state, roel::nn::Precision::fp32); }
BENCHMARK(sac_update)->Unit(benchmark::kMillisecond);
/// The same update in the bf16 compute mode (nn/gemm.hpp); registered where the CPU has it.
void sac_update_bf16(benchmark::State& state) { update(state, roel::nn::Precision::bf16); }
const bool sac_update_bf16_registered = [] {
  if (!roel::nn::bf16_unavailable_reason(roel::nn::built_with_onednn(), roel::nn::cpu_has_avx512_bf16()))
    benchmark::RegisterBenchmark("sac_update_bf16", sac_update_bf16)->Unit(benchmark::kMillisecond);
  return true;
}();

/// Training wall time until the deterministic policy's mean return over 10 evaluation
/// episodes exceeds −200 (evaluations every 1,000 steps from 3,000 on, not timed), the
/// test's configuration, `SacLearnerConfig::small_control()`: (64, 64), batch 128, one update
/// per step after 1,000 random steps, learned α, learning rates 1e-3. The argument is the seed.
void sac_pendulum_to_minus_200(benchmark::State& state) {
  for (auto _ : state) {
    const auto config = roel::rl::SacLearnerConfig::small_control();
    const auto seed = static_cast<std::uint64_t>(state.range(0));
    roel::Rng init = roel::Rng::stream(seed, {}, roel::Purpose::initialization);
    roel::Rng train_rng = roel::Rng::stream(seed, {}, roel::Purpose::exploration);
    roel::Rng eval_rng = roel::Rng::stream(seed, {}, roel::Purpose::evaluation);
    roel::rl::SacLearner<roel::envs::Pendulum> learner(config, init);
    roel::envs::Pendulum env, eval_env;
    double trained_seconds = 0.0, trained_cpu_seconds = 0.0, mean_return = -1e9;
    while (learner.environment_steps() < 30000) {
      const auto start = std::chrono::steady_clock::now();
      const double cpu_start = thread_cpu_seconds();
      for (int i = 0; i < 1000; ++i) learner.train_step(env, train_rng);
      trained_cpu_seconds += thread_cpu_seconds() - cpu_start;
      trained_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (learner.environment_steps() < 3000) continue;
      mean_return = learner.evaluate(eval_env, 10, eval_rng);
      if (mean_return > -200.0) break;
    }
    state.SetIterationTime(trained_seconds);
    state.counters["train_cpu_s"] = trained_cpu_seconds;
    state.counters["env_steps"] = double(learner.environment_steps());
    state.counters["mean_return"] = mean_return;
    state.counters["reached"] = mean_return > -200.0 ? 1.0 : 0.0;
  }
}
BENCHMARK(sac_pendulum_to_minus_200)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Arg(4)
    ->Arg(5)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kSecond);

BENCHMARK(sgemm_eigen)->Args({512, 512, 256})->Args({512, 512, 2560})->Unit(benchmark::kMicrosecond);

#ifdef ROEL_BENCH_BLAS
BENCHMARK(sgemm_openblas)->Args({512, 512, 256})->Args({512, 512, 2560})->Unit(benchmark::kMicrosecond);
#endif

}  // namespace

BENCHMARK_MAIN();
