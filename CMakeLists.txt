cmake_minimum_required(VERSION 3.20)
project(roel VERSION 0.1.0 DESCRIPTION "Rewardless open-ended learning: POET + DADS + SAC"
        LANGUAGES CXX)

# Tests, examples and benchmarks are on when roel is the top-level project, off when it is
# consumed with add_subdirectory/FetchContent.
set(_roel_top OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_roel_top ON)
endif()
option(ROEL_BUILD_TESTS "Build roel's tests" ${_roel_top})
option(ROEL_BUILD_EXAMPLES "Build the roel command and examples" ${_roel_top})
option(ROEL_BUILD_BENCH "Build the Google Benchmark programs" ${_roel_top})
option(ROEL_USE_BLAS "Route Eigen's large products to OpenBLAS (EIGEN_USE_BLAS) when it is installed" ON)
option(ROEL_USE_DNNL "Link oneDNN when it is installed, for the bf16 compute mode (nn/gemm.hpp)" ON)
option(ROEL_NATIVE "Compile roel's own targets with -march=native" OFF)
option(ROEL_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(ROEL_BUILD_PYTHON "Build the roel Python module (pybind11-dev, python3-numpy; python/)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(box2d 2.4 REQUIRED)

add_library(roel INTERFACE)
add_library(roel::roel ALIAS roel)
target_compile_features(roel INTERFACE cxx_std_20)
target_include_directories(roel INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(roel INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json box2d::box2d)

# The fast path by default (docs/architecture.md, "Speed"): OpenBLAS behind Eigen's products and
# oneDNN for bf16 whenever their packages are installed; -DROEL_USE_BLAS=OFF / -DROEL_USE_DNNL=OFF
# give the Eigen-only build. ROEL_REQUIRE (below) turns "not found" into an error.
set(ROEL_HAVE_BLAS OFF)
if(ROEL_USE_BLAS)
  set(BLA_VENDOR OpenBLAS)
  find_package(BLAS QUIET)
  if(BLAS_FOUND)
    set(ROEL_HAVE_BLAS ON)
    target_compile_definitions(roel INTERFACE EIGEN_USE_BLAS)
    target_link_libraries(roel INTERFACE ${BLAS_LIBRARIES})
  else()
    message(STATUS "roel: OpenBLAS not found (libopenblas-dev): Eigen's own GEMM")
  endif()
endif()
set(ROEL_HAVE_DNNL OFF)
if(ROEL_USE_DNNL)
  find_package(dnnl CONFIG QUIET)
  if(dnnl_FOUND)
    set(ROEL_HAVE_DNNL ON)
    # nn/gemm.hpp sets oneDNN's OpenMP team to one thread per calling thread: libgomp directly.
    find_library(ROEL_GOMP_LIBRARY NAMES gomp libgomp.so.1
                 HINTS ${CMAKE_CXX_IMPLICIT_LINK_DIRECTORIES})
    target_compile_definitions(roel INTERFACE ROEL_HAVE_DNNL)
    target_link_libraries(roel INTERFACE DNNL::dnnl ${ROEL_GOMP_LIBRARY})
  else()
    message(STATUS "roel: oneDNN not found (libdnnl-dev): no bf16 compute mode")
  endif()
endif()

# Warnings and optimization flags for roel's own targets only (never exported).
add_library(roel_build_flags INTERFACE)
target_compile_options(roel_build_flags INTERFACE -Wall -Wextra -Wpedantic)
if(ROEL_NATIVE)
  target_compile_options(roel_build_flags INTERFACE -march=native)
else()
  # Vectorized where the CPU can run it: AVX2 + FMA, what Eigen is fast with on this class of
  # machine — only when the building CPU has them (a compiler that accepts the flags is not
  # enough: the tests run here and would die with an illegal instruction). Cross builds and
  # ROEL_AVX2=OFF get the compiler's baseline.
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-mavx2 -mfma")
  check_cxx_source_runs([=[
    int main() {
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 0 : 1;
    }]=] ROEL_CPU_HAS_AVX2_FMA)
  unset(CMAKE_REQUIRED_FLAGS)
  option(ROEL_AVX2 "Compile roel's own targets with -mavx2 -mfma (default: when this CPU has them)"
         ${ROEL_CPU_HAS_AVX2_FMA})
  if(ROEL_AVX2)
    target_compile_options(roel_build_flags INTERFACE -mavx2 -mfma)
  endif()
endif()

# Optional PNG rendering through Cairo (without it, rendering writes SVG only).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(CAIRO QUIET IMPORTED_TARGET cairo)
endif()
if(CAIRO_FOUND)
  # roel::cairo — link it (besides roel::roel) to get PNG/GIF output from roel/render.hpp.
  add_library(roel_cairo INTERFACE)
  add_library(roel::cairo ALIAS roel_cairo)
  set_target_properties(roel_cairo PROPERTIES EXPORT_NAME cairo)
  target_link_libraries(roel_cairo INTERFACE PkgConfig::CAIRO)
  target_compile_definitions(roel_cairo INTERFACE ROEL_HAVE_CAIRO)
endif()

# Optional MPI (Debian: libopenmpi-dev openmpi-bin) for roel::exec::MpiExecutor (roel/exec/mpi.hpp).
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  # roel::mpi — link it (besides roel::roel) to run POET across processes and nodes.
  add_library(roel_mpi INTERFACE)
  add_library(roel::mpi ALIAS roel_mpi)
  set_target_properties(roel_mpi PROPERTIES EXPORT_NAME mpi)
  target_link_libraries(roel_mpi INTERFACE MPI::MPI_CXX)
  target_compile_definitions(roel_mpi INTERFACE ROEL_HAVE_MPI)
endif()

# Optional components whose absence must not pass silently: each one named here fails the
# configure when missing (scripts/test.sh, and so CI, names them all). Without this a machine
# lacking, say, MPI would build fine and quietly run fewer tests.
set(ROEL_REQUIRE "" CACHE STRING
    "Optional components that must be found, a ;-list of: cairo mpi blas dnnl python ffmpeg")
find_program(ROEL_FFMPEG ffmpeg)
foreach(_roel_component IN LISTS ROEL_REQUIRE)
  if(_roel_component STREQUAL "cairo")
    set(_roel_found ${CAIRO_FOUND})
    set(_roel_packages "libcairo2-dev")
  elseif(_roel_component STREQUAL "mpi")
    set(_roel_found ${MPI_CXX_FOUND})
    set(_roel_packages "libopenmpi-dev openmpi-bin")
  elseif(_roel_component STREQUAL "blas")
    set(_roel_found ${ROEL_HAVE_BLAS})
    set(_roel_packages "libopenblas-dev, and ROEL_USE_BLAS=ON")
  elseif(_roel_component STREQUAL "dnnl")
    set(_roel_found ${ROEL_HAVE_DNNL})
    set(_roel_packages "libdnnl-dev, and ROEL_USE_DNNL=ON")
  elseif(_roel_component STREQUAL "python")
    set(_roel_found ${ROEL_BUILD_PYTHON})  # python/ fails the configure itself when pybind11 is missing
    set(_roel_packages "python3-dev pybind11-dev python3-numpy, and -DROEL_BUILD_PYTHON=ON")
  elseif(_roel_component STREQUAL "ffmpeg")
    set(_roel_found ${ROEL_FFMPEG})
    set(_roel_packages "ffmpeg")
  else()
    message(FATAL_ERROR "ROEL_REQUIRE: unknown component '${_roel_component}'; "
                        "expected one of cairo, mpi, blas, dnnl, python, ffmpeg")
  endif()
  if(NOT _roel_found)
    message(FATAL_ERROR "ROEL_REQUIRE names '${_roel_component}' but it was not found "
                        "(Debian: ${_roel_packages}; scripts/install-deps.sh installs it)")
  endif()
endforeach()

# Examples first: the tests drive the `roel` command end to end when it is built.
if(ROEL_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(ROEL_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(ROEL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ROEL_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(ROEL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Installation: headers + a package config, so consumers do
#   find_package(roel CONFIG REQUIRED)  and  target_link_libraries(app PRIVATE roel::roel)
install(DIRECTORY include/roel DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(_roel_exported roel)
if(TARGET roel_cairo)
  list(APPEND _roel_exported roel_cairo)
endif()
if(TARGET roel_mpi)
  list(APPEND _roel_exported roel_mpi)
endif()
install(TARGETS ${_roel_exported} EXPORT roelTargets)
install(EXPORT roelTargets NAMESPACE roel:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/roel)
set(ROEL_CONFIG_USE_BLAS ${ROEL_HAVE_BLAS})
set(ROEL_CONFIG_HAVE_DNNL ${ROEL_HAVE_DNNL})
set(ROEL_CONFIG_HAVE_CAIRO ${CAIRO_FOUND})
set(ROEL_CONFIG_HAVE_MPI ${MPI_CXX_FOUND})
configure_package_config_file(cmake/roelConfig.cmake.in
  ${PROJECT_BINARY_DIR}/roelConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/roel)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/roelConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/roelConfig.cmake ${PROJECT_BINARY_DIR}/roelConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/roel)
