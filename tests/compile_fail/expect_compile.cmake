# Builds one compile-fail target and checks the outcome: with EXPECT=failure the build must fail
# and its output match PATTERN (the diagnostic names the missing member); with EXPECT=success it
# must build (the fixture is sound).  cmake -DBUILD_DIR=... -DTARGET=... -DEXPECT=... [-DPATTERN=...] -P
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} --target ${TARGET}
                RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(EXPECT STREQUAL "success")
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "${TARGET} should compile but failed:\n${output}")
  endif()
else()
  if(result EQUAL 0)
    message(FATAL_ERROR "${TARGET} compiled, but it lacks a member a concept requires: the concept does not check it")
  endif()
  if(NOT output MATCHES "${PATTERN}")
    message(FATAL_ERROR "${TARGET} failed to compile, but no diagnostic matches '${PATTERN}':\n${output}")
  endif()
  message(STATUS "${TARGET}: fails as expected, the diagnostic names '${PATTERN}'")
endif()
