# Example programs: examples/<name>.cpp → roel_example_<name> (quickstart); examples/roel/ → the `roel`
# command (CLI11 + toml++ for its config files).
file(GLOB _roel_example_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source IN LISTS _roel_example_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(roel_example_${name} ${source})
  target_link_libraries(roel_example_${name} PRIVATE roel::roel roel_build_flags)
  if(TARGET roel_cairo)
    target_link_libraries(roel_example_${name} PRIVATE roel_cairo)
  endif()
endforeach()

find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
add_executable(roel_command roel/main.cpp)
set_target_properties(roel_command PROPERTIES OUTPUT_NAME roel)
target_link_libraries(roel_command PRIVATE roel::roel roel_build_flags CLI11::CLI11 tomlplusplus::tomlplusplus)
if(TARGET roel_cairo)
  target_link_libraries(roel_command PRIVATE roel_cairo)
endif()
install(TARGETS roel_command RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# `roel train --executor mpi` across processes and nodes (roel::mpi): only when MPI is found.
if(TARGET roel_mpi)
  target_link_libraries(roel_command PRIVATE roel_mpi)
endif()
