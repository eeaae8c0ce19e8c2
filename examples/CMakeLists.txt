# Example programs: examples/<name>.cpp → roel_example_<name> (the `roel` command comes later).
file(GLOB _roel_example_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source IN LISTS _roel_example_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(roel_example_${name} ${source})
  target_link_libraries(roel_example_${name} PRIVATE roel::roel roel_build_flags)
  if(TARGET roel_cairo)
    target_link_libraries(roel_example_${name} PRIVATE roel_cairo)
  endif()
endforeach()

# Across processes and nodes (roel::mpi): only when MPI is found.
if(TARGET roel_mpi)
  add_subdirectory(mpi)
endif()
