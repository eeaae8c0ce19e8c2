# The `roel` Python package: the compiled extension roel/_roel (pybind11, python/module.cpp)
# beside the pure-Python roel/__init__.py, assembled in <build>/python/roel so that
# PYTHONPATH=<build>/python (or scripts/install-python.sh's roel.pth) imports it.
#
# The interpreter is Debian's /usr/bin/python3 unless -DPython_EXECUTABLE says otherwise:
# pybind11-dev and python3-numpy are Debian's packages for that Python (a pyenv or venv Python
# ahead on PATH has neither).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 2.6 CONFIG REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)

set(_roel_python_dir ${PROJECT_BINARY_DIR}/python/roel)
# NO_EXTRAS: no link-time optimization (the roel command has none either; LTO doubled the link time).
pybind11_add_module(roel_python MODULE NO_EXTRAS module.cpp)
set_target_properties(roel_python PROPERTIES OUTPUT_NAME _roel LIBRARY_OUTPUT_DIRECTORY ${_roel_python_dir})
# The command's headers (examples/roel/): the binding runs the same subcommands.
target_include_directories(roel_python PRIVATE ${PROJECT_SOURCE_DIR}/examples/roel)
target_link_libraries(roel_python PRIVATE roel::roel roel_build_flags CLI11::CLI11 tomlplusplus::tomlplusplus)
if(TARGET roel_cairo)
  target_link_libraries(roel_python PRIVATE roel_cairo)
endif()
# The pure-Python half, copied beside the extension at build time.
add_custom_command(TARGET roel_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/roel/__init__.py ${_roel_python_dir}/__init__.py)
set(ROEL_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "the Python roel's module is built for")

# `cmake --install <build> --component python`: the package into Python's site directory for
# locally installed packages (Debian: /usr/local/lib/python3.X/dist-packages).
execute_process(COMMAND ${Python_EXECUTABLE} -c
  "import sysconfig; print(sysconfig.get_path('platlib', 'posix_local' if 'posix_local' in sysconfig.get_scheme_names() else 'posix_prefix'))"
  OUTPUT_VARIABLE _roel_site OUTPUT_STRIP_TRAILING_WHITESPACE)
set(ROEL_PYTHON_INSTALL_DIR ${_roel_site} CACHE PATH "where `cmake --install --component python` puts the roel package")
install(TARGETS roel_python LIBRARY DESTINATION ${ROEL_PYTHON_INSTALL_DIR}/roel COMPONENT python EXCLUDE_FROM_ALL)
install(FILES roel/__init__.py DESTINATION ${ROEL_PYTHON_INSTALL_DIR}/roel COMPONENT python EXCLUDE_FROM_ALL)
