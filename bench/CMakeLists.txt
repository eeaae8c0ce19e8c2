# Google Benchmark programs: bench/bench_<area>.cpp → roel_bench_<area>, built as roel::roel is
# (OpenBLAS under Eigen with ROEL_USE_BLAS, the default; Eigen's own GEMM with -DROEL_USE_BLAS=OFF).
# An Eigen-only tree adds, when OpenBLAS is installed, roel_bench_<area>_blas twins (the same code
# with EIGEN_USE_BLAS), so one tree shows both backends; bench/compare.sh builds two trees instead.
find_package(benchmark REQUIRED)
set(BLA_VENDOR OpenBLAS)
find_package(BLAS QUIET)
# The _blas twins are for measuring (docs/benchmarks.md); scripts/test.sh, which only checks that
# the benchmarks build, turns them off to save half the benchmarks' compile time.
option(ROEL_BENCH_BLAS_VARIANTS "Also build each benchmark with EIGEN_USE_BLAS (roel_bench_<area>_blas)" ON)

file(GLOB _roel_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source IN LISTS _roel_bench_sources)
  get_filename_component(name ${source} NAME_WE)
  string(REPLACE "bench_" "" name ${name})
  set(variants roel_bench_${name})
  if(BLAS_FOUND AND ROEL_BENCH_BLAS_VARIANTS AND NOT ROEL_HAVE_BLAS)
    list(APPEND variants roel_bench_${name}_blas)
  endif()
  foreach(target IN LISTS variants)
    add_executable(${target} ${source})
    target_link_libraries(${target} PRIVATE roel::roel roel_build_flags benchmark::benchmark)
    if(TARGET roel_cairo)
      target_link_libraries(${target} PRIVATE roel_cairo)
    endif()
    if(target MATCHES "_blas$" OR ROEL_HAVE_BLAS)
      target_compile_definitions(${target} PRIVATE EIGEN_USE_BLAS ROEL_BENCH_BLAS)
      target_link_libraries(${target} PRIVATE ${BLAS_LIBRARIES})
    endif()
  endforeach()
endforeach()
