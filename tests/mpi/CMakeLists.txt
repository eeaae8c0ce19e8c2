# POET across processes: runs under mpiexec and compares with the serial executor bit for bit;
# a worker rank that dies stops the run with a valid checkpoint, which resumes on 3 ranks.
add_executable(roel_test_mpi test_mpi.cpp)
target_link_libraries(roel_test_mpi PRIVATE roel::roel roel_mpi roel_build_flags roel_test_support)

# OpenMPI refuses root (CI runs as root) and more ranks than cores unless told; in containers
# its shared-memory transport's single-copy mode (CMA, needs ptrace rights) must be off.
set(_roel_mpiexec ${MPIEXEC_EXECUTABLE})
set(_roel_mpiexec_flags ${MPIEXEC_PREFLAGS})
execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE _roel_mpiexec_version ERROR_QUIET)
set(_roel_mpi_environment "")
if(_roel_mpiexec_version MATCHES "Open MPI|OpenRTE")
  list(APPEND _roel_mpiexec_flags --allow-run-as-root --oversubscribe)
  set(_roel_mpi_environment
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")
endif()

add_test(NAME mpi_matches_serial
  COMMAND ${_roel_mpiexec} ${_roel_mpiexec_flags} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:roel_test_mpi> --mode compare)
add_test(NAME mpi_worker_death
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/worker_death.sh $<TARGET_FILE:roel_test_mpi>
    ${_roel_mpiexec} ${_roel_mpiexec_flags} ${MPIEXEC_NUMPROC_FLAG})
add_test(NAME mpi_matches_serial_coordinator_only
  COMMAND ${_roel_mpiexec} ${_roel_mpiexec_flags} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:roel_test_mpi> --mode compare
    --coordinator-only)
set_tests_properties(mpi_matches_serial mpi_matches_serial_coordinator_only mpi_worker_death PROPERTIES
  LABELS "mpi" TIMEOUT 300 ENVIRONMENT "${_roel_mpi_environment}")

# The roel command across ranks: `roel train --executor mpi` equals `roel train --threads 1`.
if(TARGET roel_command)
  add_test(NAME command_mpi
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/command_mpi.sh $<TARGET_FILE:roel_command> ${PROJECT_SOURCE_DIR}
      ${_roel_mpiexec} ${_roel_mpiexec_flags} ${MPIEXEC_NUMPROC_FLAG})
  set_tests_properties(command_mpi PROPERTIES LABELS "mpi;command" TIMEOUT 600 ENVIRONMENT "${_roel_mpi_environment}")
endif()
