# Compile-fail tests of the concept diagnostics a user meets first: a user's environment or
# learner missing one member, plugged into POET<Env, Learner>, must fail to compile with a message
# naming that member. Each case is a target left out of `all`, built by its ctest through
# expect_compile.cmake; `compiles_user_poet` builds the same fixture complete, so a failure can
# only come from the member left out.
set(_roel_compile_cases
  # name                        definitions                                      expected diagnostic
  "compiles_user_poet|ROEL_NOTHING_OMITTED|"
  "compile_fail_environment_step|ROEL_OMIT_STEP|env\\.step\\(action\\)"
  "compile_fail_learner_score|ROEL_OMIT_SCORE|agent\\.score\\(env, rng\\)"
  "compile_fail_encoding_distance|ROEL_ENCODING_DISTANCE|needs the encoding.s distance: double distance")
foreach(case IN LISTS _roel_compile_cases)
  string(REPLACE "|" ";" fields "${case}")
  list(GET fields 0 name)
  list(GET fields 1 definition)
  list(GET fields 2 pattern)
  add_executable(roel_${name} EXCLUDE_FROM_ALL user_poet.cpp)
  target_link_libraries(roel_${name} PRIVATE roel::roel)
  target_compile_definitions(roel_${name} PRIVATE ${definition})
  target_compile_options(roel_${name} PRIVATE -O0)  # only the diagnostics matter: compile fast
  if(pattern STREQUAL "")
    set(expect success)
  else()
    set(expect failure)
  endif()
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DTARGET=roel_${name} -DEXPECT=${expect}
            "-DPATTERN=${pattern}" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_compile.cmake)
  # One at a time: each builds in the shared build tree.
  set_tests_properties(${name} PROPERTIES LABELS "compile" TIMEOUT 300 RESOURCE_LOCK roel_build_tree)
endforeach()
