# roel_example_train_mpi — ROEL across MPI ranks (built only when MPI is found).
add_executable(roel_example_train_mpi train_mpi.cpp)
target_link_libraries(roel_example_train_mpi PRIVATE roel::roel roel_mpi roel_build_flags)
