// The MLP of roel's networks, 44 → 512 → 512 → 8, forward and forward+backward at batch 256
// and 1, beside the raw sgemm of the same shapes (Eigen's GEMM and, in the _blas build,
// OpenBLAS's cblas_sgemm), so the fraction of the machine's peak is visible in one run.
// Counters: GFLOP/s on the multiply-adds the kernel must do (2 FLOPs each).
#include <benchmark/benchmark.h>

#include "sgemm_peak.hpp"

#include <roel/nn/mlp.hpp>

namespace {

using roel_bench::set_gflops;
using roel_bench::sgemm_eigen;
#ifdef ROEL_BENCH_BLAS
using roel_bench::sgemm_openblas;
#endif

using roel::Matrix;
using roel::nn::Mlp;

Mlp<float> make_mlp() {
  roel::Rng rng(1);
  return Mlp<float>({44, {512, 512}, 8}, roel::nn::Init::glorot_uniform, rng);
}

double forward_flops(int batch) { return 2.0 * (44.0 * 512 + 512.0 * 512 + 512.0 * 8) * batch; }
// Backward: weight gradients for every layer + input gradients of layers 2 and 3.
double backward_flops(int batch) {
  return 2.0 * (44.0 * 512 + 512.0 * 512 + 512.0 * 8) * batch + 2.0 * (512.0 * 512 + 512.0 * 8) * batch;
}

void mlp_forward(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  const auto mlp = make_mlp();
  const Matrix x = Matrix::Random(44, batch);
  Mlp<float>::Workspace ws;
  for (auto _ : state) benchmark::DoNotOptimize(mlp.forward(x, ws).data());
  set_gflops(state, forward_flops(batch));
}

void mlp_forward_backward(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  const auto mlp = make_mlp();
  const Matrix x = Matrix::Random(44, batch);
  const Matrix dy = Matrix::Random(8, batch);
  roel::Vector gradient = roel::Vector::Zero(mlp.parameter_count());
  Mlp<float>::Workspace ws;
  for (auto _ : state) {
    mlp.forward(x, ws);
    mlp.backward(dy, ws, &gradient);
    benchmark::DoNotOptimize(gradient.data());
  }
  set_gflops(state, forward_flops(batch) + backward_flops(batch));
}

#ifdef ROEL_BENCH_BLAS
BENCHMARK(sgemm_openblas)
    ->Args({512, 512, 256})
    ->Args({512, 512, 2560})
    ->Args({512, 44, 256})
    ->Unit(benchmark::kMicrosecond);
#endif

}  // namespace

BENCHMARK(mlp_forward)->Arg(256)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(mlp_forward_backward)->Arg(256)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(sgemm_eigen)
    ->Args({512, 512, 256})
    ->Args({512, 512, 2560})
    ->Args({512, 44, 256})
    ->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
