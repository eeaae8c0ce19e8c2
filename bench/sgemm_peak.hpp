#pragma once
// Shared by the benchmark programs: the GFLOP/s counter, and the raw sgemm of a run (Eigen's
// product, which the _blas build routes to OpenBLAS, and cblas_sgemm itself) so every program
// shows its kernels beside the machine's peak measured in the same run. compare.py takes the
// peak from the `sgemm_openblas` rows.
#include <benchmark/benchmark.h>

#include <roel/core/types.hpp>

#ifdef ROEL_BENCH_BLAS
#include <cblas.h>
#endif

namespace roel_bench {

inline void set_gflops(benchmark::State& state, double flops_per_iteration) {
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops_per_iteration * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

/// (m × k) · (k × n) through Eigen; args {m, k, n}.
inline void sgemm_eigen(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0)), k = static_cast<int>(state.range(1)),
            n = static_cast<int>(state.range(2));
  const roel::Matrix a = roel::Matrix::Random(m, k), b = roel::Matrix::Random(k, n);
  roel::Matrix c(m, n);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
  }
  set_gflops(state, 2.0 * m * k * n);
}

#ifdef ROEL_BENCH_BLAS
/// The same product through cblas_sgemm directly: the practical peak of the machine.
inline void sgemm_openblas(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0)), k = static_cast<int>(state.range(1)),
            n = static_cast<int>(state.range(2));
  const roel::Matrix a = roel::Matrix::Random(m, k), b = roel::Matrix::Random(k, n);
  roel::Matrix c(m, n);
  for (auto _ : state) {
    cblas_sgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, m, n, k, 1.0f, a.data(), m, b.data(), k, 0.0f, c.data(), m);
    benchmark::DoNotOptimize(c.data());
  }
  set_gflops(state, 2.0 * m * k * n);
}
#endif

}  // namespace roel_bench
