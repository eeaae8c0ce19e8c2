// The numbers that decide how long a paper-scale run takes: one full DADS training step on
// BipedalWalker (collect 500 steps, 8 skill-dynamics steps, 64 SAC updates on batches relabelled
// with eq. 3 over all 20 skills; (512, 512) networks everywhere), and one POET score
// (5 deterministic episodes, intrinsic reward per step) as PATA-EC and the MC evaluate it.
// Both on 1 and 2 lanes (exec/lanes.hpp: a pair's job using a spare core), and the agent state's
// serialization (what an MPI job carries), the inputs of scripts/mpi-model.py.
#include <benchmark/benchmark.h>

#include <roel/dads/learner.hpp>
#include <roel/envs/bipedal_walker.hpp>
#include <roel/exec/lanes.hpp>
#include <roel/io/safetensors.hpp>

namespace {

using Learner = roel::dads::DadsLearner<roel::envs::BipedalWalker>;

Learner warmed_up_learner(roel::nn::Precision precision = roel::nn::Precision::fp32) {
  roel::Rng init(1);
  roel::dads::DadsLearnerConfig config;
  config.agent.sac.precision = config.dynamics.precision = precision;
  Learner learner(config, roel::dads::DiscreteUniformPrior(20), init);
  roel::envs::BipedalWalker env(roel::envs::TerrainEncoding::flat(), 1);
  roel::Rng rng(2);
  learner.train(env, 2, rng);  // replay past one batch, so every step does all its updates
  return learner;
}

void training_step(benchmark::State& state, roel::nn::Precision precision) {
  roel::exec::LanePool lanes(static_cast<std::size_t>(state.range(0)));
  const roel::exec::LaneScope scope(&lanes);
  Learner learner = warmed_up_learner(precision);
  roel::envs::BipedalWalker env(roel::envs::TerrainEncoding::flat(), 1);
  roel::Rng rng(3);
  for (auto _ : state) benchmark::DoNotOptimize(learner.train_step(env, rng).updates);
  state.counters["env_steps/s"] = benchmark::Counter(500, benchmark::Counter::kIsIterationInvariantRate);
}
/// The lane counts and timing every walker benchmark here runs with.
void on_one_and_two_lanes(benchmark::internal::Benchmark* b) {
  b->ArgName("lanes")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();
}

void dads_training_step_walker(benchmark::State& state) { training_step(state, roel::nn::Precision::fp32); }
/// The same step with every network product in bf16 (SAC, skill dynamics, eq. 3).
void dads_training_step_walker_bf16(benchmark::State& state) { training_step(state, roel::nn::Precision::bf16); }
const bool bf16_registered = [] {
  if (!roel::nn::bf16_unavailable_reason(roel::nn::built_with_onednn(), roel::nn::cpu_has_avx512_bf16()))
    benchmark::RegisterBenchmark("dads_training_step_walker_bf16", dads_training_step_walker_bf16)
        ->Apply(on_one_and_two_lanes);
  return true;
}();

void dads_score_walker(benchmark::State& state) {
  roel::exec::LanePool lanes(static_cast<std::size_t>(state.range(0)));
  const roel::exec::LaneScope scope(&lanes);
  const Learner learner = warmed_up_learner();
  roel::envs::BipedalWalker env(roel::envs::TerrainEncoding::flat(), 1);
  roel::Rng rng(4);
  for (auto _ : state) benchmark::DoNotOptimize(learner.score(env, rng));
}

/// The agent's whole state to safetensors bytes and back, as an MPI job carries it.
void agent_state_round_trip(benchmark::State& state) {
  const Learner learner = warmed_up_learner();
  std::size_t bytes = 0;
  for (auto _ : state) {
    roel::io::TensorFile file;
    learner.save(file, "agent");
    const std::string serialized = roel::io::serialize_safetensors(file);
    Learner back = learner;
    back.load(roel::io::parse_safetensors(serialized, "bench"), "agent");
    bytes = serialized.size();
    benchmark::DoNotOptimize(back.agent().environment_steps());
  }
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}

}  // namespace

BENCHMARK(dads_training_step_walker)->Apply(on_one_and_two_lanes);
BENCHMARK(dads_score_walker)->Apply(on_one_and_two_lanes);
BENCHMARK(agent_state_round_trip)->Unit(benchmark::kMillisecond)->Iterations(5);

BENCHMARK_MAIN();
