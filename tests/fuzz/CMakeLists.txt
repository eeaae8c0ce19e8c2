# libFuzzer targets (clang only): configure a separate build with
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-14 -DROEL_BUILD_FUZZ=ON
# and run e.g. build-fuzz/tests/fuzz/roel_fuzz_safetensors tests/fuzz/corpus/safetensors.
# scripts/fuzz.sh builds them and runs each for a bounded time (CI runs it from scripts/test.sh).
foreach(target safetensors config checkpoint)
  add_executable(roel_fuzz_${target} fuzz_${target}.cpp)
  target_include_directories(roel_fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(roel_fuzz_${target} PRIVATE roel::roel roel_build_flags)
  target_compile_options(roel_fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g)
  target_link_options(roel_fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()

# The roel command's TOML reader, on the command's own option set (examples/roel/).
find_package(tomlplusplus REQUIRED)
add_executable(roel_fuzz_toml_config fuzz_toml_config.cpp)
target_include_directories(roel_fuzz_toml_config PRIVATE ${PROJECT_SOURCE_DIR}/examples/roel)
target_link_libraries(roel_fuzz_toml_config PRIVATE roel::roel roel_build_flags tomlplusplus::tomlplusplus)
target_compile_options(roel_fuzz_toml_config PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g)
target_link_options(roel_fuzz_toml_config PRIVATE -fsanitize=fuzzer,address,undefined)
