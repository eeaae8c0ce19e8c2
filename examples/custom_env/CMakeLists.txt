# A stand-alone project that uses an installed roel:
#   cmake -S examples/custom_env -B build-custom -DCMAKE_PREFIX_PATH=<roel's install prefix>
#   cmake --build build-custom && build-custom/custom_env
cmake_minimum_required(VERSION 3.20)
project(roel_custom_env LANGUAGES CXX)
find_package(roel CONFIG REQUIRED)
add_executable(custom_env main.cpp)
target_link_libraries(custom_env PRIVATE roel::roel)
