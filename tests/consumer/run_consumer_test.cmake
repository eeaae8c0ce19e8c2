# Installs roel from ROEL_BINARY_DIR into a fresh prefix under WORK_DIR and builds the consumer
# project and examples/custom_env against it with find_package(roel CONFIG REQUIRED). Fails on
# any step.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
run(${CMAKE_COMMAND} --install ${ROEL_BINARY_DIR} --prefix ${prefix})
run(${CMAKE_COMMAND} -S ${ROEL_SOURCE_DIR}/tests/consumer/project -B ${WORK_DIR}/build
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/consumer)
message(STATUS "consumer project built and ran against ${prefix}")
# examples/custom_env: a user's own evolvable environment under POET + DADS, same prefix.
run(${CMAKE_COMMAND} -S ${ROEL_SOURCE_DIR}/examples/custom_env -B ${WORK_DIR}/custom_env
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/custom_env)
run(${WORK_DIR}/custom_env/custom_env)
message(STATUS "examples/custom_env built and ran against ${prefix}")
