# One doctest executable per area: tests/test_<area>.cpp → roel_test_<area>, one ctest each.
# Few translation units on purpose: Eigen is expensive to compile.
find_package(doctest REQUIRED)

add_library(roel_doctest_main STATIC doctest_main.cpp)
target_link_libraries(roel_doctest_main PUBLIC doctest::doctest roel::roel roel_build_flags)
# tests/support/: what the test programs share (scratch directories, tiny learners and settings).
add_library(roel_test_support INTERFACE)
target_include_directories(roel_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(roel_doctest_main PUBLIC roel_test_support)
if(TARGET roel_cairo)
  target_link_libraries(roel_doctest_main PUBLIC roel_cairo)
endif()

# Test cases to leave out, as a doctest filter ("*Pendulum*,*discovers*"): the sanitizer build
# (scripts/sanitize.sh) skips the long learning runs, which the normal build runs in full.
set(ROEL_TEST_EXCLUDE "" CACHE STRING "doctest --test-case-exclude filter for every unit suite")
set(_roel_test_args)
if(ROEL_TEST_EXCLUDE)
  set(_roel_test_args "--test-case-exclude=${ROEL_TEST_EXCLUDE}")
endif()

# One precompiled header for every suite, of the stable headers they all parse (the standard
# library, Eigen, JSON, oneDNN, doctest: test_io parses in 4.5 CPU-s instead of 7.1, see
# docs/reliability.md "CI time"). roel's own headers stay out: editing one then rebuilds no PCH,
# and each suite still checks that the roel headers it includes include what they use.
set(_roel_test_pch_headers <algorithm> <array> <cmath> <cstdint> <filesystem> <fstream>
  <functional> <map> <memory> <optional> <random> <span> <sstream> <string> <string_view>
  <utility> <vector> <Eigen/Core> <nlohmann/json.hpp> <doctest/doctest.h>)
if(ROEL_HAVE_DNNL)
  list(APPEND _roel_test_pch_headers <oneapi/dnnl/dnnl.hpp>)
endif()
# CMake builds a PCH only for a target with a source: an empty one, written once (file(CONFIGURE)
# leaves an unchanged file alone, so a new configure rebuilds nothing).
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/roel_test_pch.cpp CONTENT "// builds the suites' PCH\n")
add_library(roel_test_pch OBJECT ${CMAKE_CURRENT_BINARY_DIR}/roel_test_pch.cpp)
target_link_libraries(roel_test_pch PRIVATE roel_doctest_main)
target_precompile_headers(roel_test_pch PRIVATE ${_roel_test_pch_headers})

file(GLOB _roel_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# roel_unit_tests builds every suite in one make/ninja invocation, so `-j` compiles them side by
# side (a list of --target names is built one target after another).
add_custom_target(roel_unit_tests)
foreach(source IN LISTS _roel_test_sources)
  get_filename_component(area ${source} NAME_WE)
  string(REPLACE "test_" "" area ${area})
  add_executable(roel_test_${area} ${source})
  add_dependencies(roel_unit_tests roel_test_${area})
  target_link_libraries(roel_test_${area} PRIVATE roel_doctest_main)
  target_precompile_headers(roel_test_${area} REUSE_FROM roel_test_pch)  # CMake adds -Winvalid-pch
  add_test(NAME ${area} COMMAND roel_test_${area} ${_roel_test_args})
  set_tests_properties(${area} PROPERTIES LABELS "unit" TIMEOUT 900)
endforeach()
# With ffmpeg required (ROEL_REQUIRE), the GIF tests must find it instead of testing the
# "ffmpeg is not on PATH" branch.
if("ffmpeg" IN_LIST ROEL_REQUIRE)
  target_compile_definitions(roel_test_render PRIVATE ROEL_EXPECT_FFMPEG)
endif()
# The roel command's settings and TOML reader (examples/roel: the command's, not the library's).
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
target_link_libraries(roel_test_command_settings PRIVATE CLI11::CLI11 tomlplusplus::tomlplusplus)
target_include_directories(roel_test_command_settings PRIVATE ${PROJECT_SOURCE_DIR}/examples/roel)
# The shipped skills (models/) load as the command loads runs (examples/roel/runs.hpp).
target_link_libraries(roel_test_models PRIVATE CLI11::CLI11 tomlplusplus::tomlplusplus)
target_include_directories(roel_test_models PRIVATE ${PROJECT_SOURCE_DIR}/examples/roel)
target_compile_definitions(roel_test_models PRIVATE ROEL_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# The roel command end to end: train → dads → eval → render → select on tiny settings, and
# bad inputs that must exit with code 2 and one error line.
if(TARGET roel_command)
  add_test(NAME command_end_to_end
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/command/end_to_end.sh $<TARGET_FILE:roel_command>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/command)
  set_tests_properties(command_end_to_end PROPERTIES LABELS "command" TIMEOUT 900)
endif()

# The concept diagnostics a user meets first: compile-fail tests (tests/compile_fail/).
add_subdirectory(compile_fail)

# Across processes: POET under mpiexec equals the serial run (only when MPI is found).
if(TARGET roel_mpi)
  add_subdirectory(mpi)
endif()

# The package as our users consume it: install into a temporary prefix, then configure,
# build and run a tiny project that does find_package(roel) and #include <roel/poet.hpp>.
add_test(NAME consumer_project
  COMMAND ${CMAKE_COMMAND}
    -DROEL_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DROEL_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(consumer_project PROPERTIES LABELS "package" TIMEOUT 600)

# The kill -9 test (tests/reliability/): a small ROEL run killed at random moments and resumed,
# ending equal to the uninterrupted run.
add_executable(roel_crash_run reliability/crash_run.cpp)
target_link_libraries(roel_crash_run PRIVATE roel::roel roel_build_flags roel_test_support)
add_test(NAME kill_resume
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reliability/kill_resume.sh $<TARGET_FILE:roel_crash_run>
    ${CMAKE_CURRENT_BINARY_DIR}/kill_resume 25)
set_tests_properties(kill_resume PROPERTIES LABELS "reliability" TIMEOUT 120)

# The Python module with pytest (tests/python/): Gymnasium conventions, training from Python,
# and `roel report` loaded in headless Chromium. Only when the module is built (ROEL_BUILD_PYTHON).
if(TARGET roel_python)
  add_test(NAME python
    COMMAND ${ROEL_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python PROPERTIES LABELS "python" TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
endif()

# Every C++ file is laid out as .clang-format says (clang-format 14, Debian 12's; `clang-format
# -i FILE` fixes one). Without clang-format the test fails and says how to install it.
find_program(ROEL_CLANG_FORMAT NAMES clang-format-14 clang-format)
file(GLOB_RECURSE _roel_cxx_files CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/include/*.hpp ${PROJECT_SOURCE_DIR}/examples/*.hpp ${PROJECT_SOURCE_DIR}/examples/*.cpp
  ${PROJECT_SOURCE_DIR}/tests/*.hpp ${PROJECT_SOURCE_DIR}/tests/*.cpp ${PROJECT_SOURCE_DIR}/bench/*.hpp
  ${PROJECT_SOURCE_DIR}/bench/*.cpp ${PROJECT_SOURCE_DIR}/python/*.cpp)
if(ROEL_CLANG_FORMAT)
  add_test(NAME format COMMAND ${ROEL_CLANG_FORMAT} --dry-run --Werror ${_roel_cxx_files})
else()
  add_test(NAME format COMMAND ${CMAKE_COMMAND} -E echo "clang-format not found: apt-get install clang-format-14")
  set_tests_properties(format PROPERTIES WILL_FAIL TRUE)
endif()
set_tests_properties(format PROPERTIES LABELS "style" TIMEOUT 120)

# Every folder of include/roel is its namespace (core/ and the top-level headers: roel) and the
# folders include one another without a cycle (docs/architecture.md, "Areas"); tests/layout.py
# prints each violation with its file and line.
find_program(ROEL_LAYOUT_PYTHON NAMES python3 REQUIRED)
add_test(NAME layout COMMAND ${ROEL_LAYOUT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/layout.py ${PROJECT_SOURCE_DIR}/include/roel)
set_tests_properties(layout PROPERTIES LABELS "style" TIMEOUT 60)

# The permutation tests behind docs/results.md's "Using the skills" p-values
# (scripts/using-skills-report.py) against brute-force oracles (tests/report_statistics.py).
add_test(NAME report_statistics COMMAND ${ROEL_LAYOUT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/report_statistics.py)
set_tests_properties(report_statistics PROPERTIES LABELS "unit" TIMEOUT 120)
