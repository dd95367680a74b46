# The Python module (import flotilla): pybind11 over the libraries the
# command line runs, for Debian's python3 (whose numpy and pybind11 setup.sh
# installs). The package lands in <build>/python/flotilla: put <build>/python
# on PYTHONPATH (docs/python.md).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's interpreter, not one earlier on PATH (pyenv and the like) that
  # lacks Debian's numpy.
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
# The interpreter the tests run the module with (tests/CMakeLists.txt).
set(FLOTILLA_PYTHON_EXECUTABLE "${Python_EXECUTABLE}" PARENT_SCOPE)

pybind11_add_module(flotilla_python MODULE module.cc columns.cc synth_bindings.cc sim_bindings.cc run_bindings.cc)
set_target_properties(flotilla_python PROPERTIES
  OUTPUT_NAME _flotilla
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/flotilla)
target_include_directories(flotilla_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_python PRIVATE flotilla_io flotilla_report)
flotilla_warnings(flotilla_python)

# The pure-Python face of the package, beside the module.
set(FLOTILLA_PY_SOURCES flotilla/__init__.py flotilla/_tables.py flotilla/runs.py)
foreach(f ${FLOTILLA_PY_SOURCES})
  add_custom_command(
    OUTPUT ${PROJECT_BINARY_DIR}/python/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${PROJECT_BINARY_DIR}/python/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND FLOTILLA_PY_OUTPUTS ${PROJECT_BINARY_DIR}/python/${f})
endforeach()
add_custom_target(flotilla_python_files ALL DEPENDS ${FLOTILLA_PY_OUTPUTS})
add_dependencies(flotilla_python flotilla_python_files)
