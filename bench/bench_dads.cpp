// The DADS reward kernel (eq. 3) at the paper's size: 256 transitions, skill dynamics
// 44 → 512 → 512 → (4 logits + 4×24 means), observation 24, skill 20.
//   BM_dads_reward_one_hot_enumerated   20 one-hot skills, all enumerated (L = 19)
//   BM_dads_reward_continuous_L100      continuous 20-d skills, L = 100 prior samples
//   BM_dads_reward_naive_one_hot        the tiled reference implementation (tests' oracle)
//   BM_skill_dynamics_train_8_steps     one DADS iteration of dynamics training (8 × batch 256)
//   *_bf16                              the same in the bf16 compute mode (nn/gemm.hpp), and
//   BM_bf16_gemm_512x512_times_512x2560 its practical peak: one product through nn::gemm in bf16
// Counter GFLOP/s counts the FLOPs the kernel must do (dads_reward_flops): W_s·s once per
// transition, W_z·z per evaluation unless one-hot, and every later layer per evaluation.
// bench/reference/dads.py prints the PyTorch times under the same names.
#include <benchmark/benchmark.h>

#include <roel/dads/dads_reward.hpp>
#include <roel/dads/skill_dynamics.hpp>
#include <roel/dads/skill_prior.hpp>
#include <roel/exec/lanes.hpp>

namespace {

constexpr int observation_dim = 24;
constexpr int skill_count = 20;
constexpr int transitions = 256;

roel::dads::SkillDynamics<float> paper_dynamics(roel::Rng& rng, int skill_dim,
                                                roel::nn::Precision precision = roel::nn::Precision::fp32) {
  roel::dads::SkillDynamicsConfig config;
  config.observation_dim = observation_dim;
  config.skill_dim = skill_dim;
  config.precision = precision;
  return roel::dads::SkillDynamics<float>(config, rng);
}

struct Batch {
  roel::Matrix observations, next_observations, skills;
};

Batch random_batch(roel::Rng& rng, const roel::Matrix& skills) {
  Batch b;
  b.observations.resize(observation_dim, transitions);
  for (Eigen::Index i = 0; i < b.observations.size(); ++i) b.observations(i) = static_cast<float>(rng.normal());
  b.next_observations = b.observations;
  for (Eigen::Index i = 0; i < b.next_observations.size(); ++i)
    b.next_observations(i) += static_cast<float>(0.1 * rng.normal());
  b.skills = skills;
  return b;
}

void set_flops(benchmark::State& state, double flops) {
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops * 1e-9 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void one_hot_enumerated(benchmark::State& state, Eigen::Index chunk_columns, std::size_t lanes = 1,
                        roel::nn::Precision precision = roel::nn::Precision::fp32) {
  roel::exec::LanePool pool(lanes);
  const roel::exec::LaneScope scope(&pool);
  roel::Rng rng(1);
  const auto dynamics = paper_dynamics(rng, skill_count, precision);
  const roel::dads::DiscreteUniformPrior prior(skill_count);
  const Batch b = random_batch(rng, prior.sample(rng, transitions));
  roel::dads::DadsRewardWorkspace<float> ws;
  if (chunk_columns > 0) ws.chunk_columns = chunk_columns;
  roel::Vector rewards(transitions);
  for (auto _ : state) {
    roel::dads::dads_reward(dynamics, b.observations, b.next_observations, b.skills, rewards, ws);
    benchmark::DoNotOptimize(rewards.data());
    benchmark::ClobberMemory();
  }
  set_flops(state, roel::dads::dads_reward_flops(dynamics, transitions, skill_count, true));
}
void BM_dads_reward_one_hot_enumerated(benchmark::State& state) { one_hot_enumerated(state, 0); }
void BM_dads_reward_one_hot_chunk(benchmark::State& state) { one_hot_enumerated(state, state.range(0)); }
void BM_dads_reward_one_hot_enumerated_bf16(benchmark::State& state) {
  one_hot_enumerated(state, 0, 1, roel::nn::Precision::bf16);
}
/// The kernel's chunks as tasks on 1 or 2 lanes (exec/lanes.hpp), per chunk size.
void BM_dads_reward_one_hot_lanes(benchmark::State& state) {
  one_hot_enumerated(state, state.range(1), static_cast<std::size_t>(state.range(0)));
}

void continuous_L100(benchmark::State& state, roel::nn::Precision precision) {
  roel::Rng rng(2);
  const auto dynamics = paper_dynamics(rng, skill_count, precision);
  const roel::dads::ContinuousUniformPrior prior(skill_count);
  const Batch b = random_batch(rng, prior.sample(rng, transitions));
  const roel::Matrix alternatives = prior.sample(rng, 100 * transitions);
  roel::dads::DadsRewardWorkspace<float> ws;
  roel::Vector rewards(transitions);
  for (auto _ : state) {
    roel::dads::dads_reward(dynamics, b.observations, b.next_observations, b.skills, alternatives, rewards, ws);
    benchmark::DoNotOptimize(rewards.data());
    benchmark::ClobberMemory();
  }
  set_flops(state, roel::dads::dads_reward_flops(dynamics, transitions, 101, false));
}
void BM_dads_reward_continuous_L100(benchmark::State& state) { continuous_L100(state, roel::nn::Precision::fp32); }
void BM_dads_reward_continuous_L100_bf16(benchmark::State& state) { continuous_L100(state, roel::nn::Precision::bf16); }

void BM_dads_reward_naive_one_hot(benchmark::State& state) {
  roel::Rng rng(1);
  const auto dynamics = paper_dynamics(rng, skill_count);
  const roel::dads::DiscreteUniformPrior prior(skill_count);
  const Batch b = random_batch(rng, prior.sample(rng, transitions));
  roel::Vector rewards(transitions);
  for (auto _ : state) {
    roel::dads::naive::dads_reward(dynamics, b.observations, b.next_observations, b.skills, nullptr, rewards);
    benchmark::DoNotOptimize(rewards.data());
  }
  set_flops(state, roel::dads::dads_reward_flops(dynamics, transitions, skill_count, true));
}

void skill_dynamics_train_8_steps(benchmark::State& state, roel::nn::Precision precision) {
  roel::Rng rng(3);
  auto dynamics = paper_dynamics(rng, skill_count, precision);
  const roel::dads::DiscreteUniformPrior prior(skill_count);
  roel::Rng data_rng(4);
  roel::Matrix skills = prior.sample(data_rng, 2048);
  Batch b;
  b.observations = roel::Matrix::Random(observation_dim, 2048);
  b.next_observations = b.observations + 0.1f * roel::Matrix::Random(observation_dim, 2048);
  for (auto _ : state) {
    benchmark::DoNotOptimize(dynamics.train(b.observations, b.next_observations, skills, 8, data_rng));
  }
}
void BM_skill_dynamics_train_8_steps(benchmark::State& state) {
  skill_dynamics_train_8_steps(state, roel::nn::Precision::fp32);
}
void BM_skill_dynamics_train_8_steps_bf16(benchmark::State& state) {
  skill_dynamics_train_8_steps(state, roel::nn::Precision::bf16);
}

// The practical peak, measured in the same run: W (512×512) · X (512×2560), the shape of the
// performance anchor (sgemm 2560×512 · 512×512), through the same Eigen product (→ OpenBLAS
// with ROEL_USE_BLAS).
void BM_sgemm_512x512_times_512x2560(benchmark::State& state) {
  const roel::Matrix w = roel::Matrix::Random(512, 512), x = roel::Matrix::Random(512, 2560);
  roel::Matrix y(512, 2560);
  for (auto _ : state) {
    y.noalias() = w * x;
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  set_flops(state, 2.0 * 512 * 512 * 2560);
}
/// The bf16 peak in the same run: the same product through nn::gemm in bf16 (factors rounded
/// on every call, as the networks do).
void BM_bf16_gemm_512x512_times_512x2560(benchmark::State& state) {
  const roel::Matrix w = roel::Matrix::Random(512, 512), x = roel::Matrix::Random(512, 2560);
  roel::Matrix y(512, 2560);
  for (auto _ : state) {
    roel::nn::gemm(roel::nn::Precision::bf16, w, x, y);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  set_flops(state, 2.0 * 512 * 512 * 2560);
}

}  // namespace

BENCHMARK(BM_sgemm_512x512_times_512x2560)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_dads_reward_one_hot_enumerated)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_dads_reward_continuous_L100)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_dads_reward_naive_one_hot)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_skill_dynamics_train_8_steps)->Unit(benchmark::kMillisecond);
// The bf16 compute mode, where the CPU has it (a machine without AVX512_BF16 skips them).
void register_bf16() {
  if (roel::nn::bf16_unavailable_reason(roel::nn::built_with_onednn(), roel::nn::cpu_has_avx512_bf16())) return;
  benchmark::RegisterBenchmark("BM_bf16_gemm_512x512_times_512x2560", BM_bf16_gemm_512x512_times_512x2560)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_dads_reward_one_hot_enumerated_bf16", BM_dads_reward_one_hot_enumerated_bf16)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_dads_reward_continuous_L100_bf16", BM_dads_reward_continuous_L100_bf16)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_skill_dynamics_train_8_steps_bf16", BM_skill_dynamics_train_8_steps_bf16)
      ->Unit(benchmark::kMillisecond);
}
// Chunk-size sweep, argument = columns per GEMM chunk (not in the PyTorch comparison).
BENCHMARK(BM_dads_reward_one_hot_chunk)->Arg(256)->Arg(1024)->Arg(2048)->Arg(5120)->Unit(benchmark::kMillisecond);
// Lanes × chunk size: 1024 columns make 5 chunks of the 256 × 20 table, 512 make 10.
BENCHMARK(BM_dads_reward_one_hot_lanes)
    ->ArgNames({"lanes", "chunk"})
    ->ArgsProduct({{1, 2}, {512, 1024}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

int main(int argc, char** argv) {
  register_bf16();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
