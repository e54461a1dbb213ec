# The Python module dsp._dsp (pybind11) and the package around it, laid out in
# ${DSP_PYTHON_OUTPUT_DIR} (default: <build>/python/dsp) so that PYTHONPATH=<build>/python imports
# it; `pip install .` (setup.py at the root) builds the same target with its own output dir.
#
# The interpreter: Debian's /usr/bin/python3 unless Python_EXECUTABLE is given (the python3 first
# on PATH may be another build, without numpy or without its headers).
option(DSP_PYTHON_REQUIRED "Fail instead of skipping the bindings when Python or pybind11 is missing" OFF)
if(DSP_PYTHON_REQUIRED)
  set(_dsp_python_missing FATAL_ERROR)
else()
  set(_dsp_python_missing STATUS)
endif()
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Interpreter of the Python bindings")
endif()
find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
if(NOT Python_FOUND)
  message(${_dsp_python_missing} "Python bindings skipped: no Python interpreter with its development files "
                 "(apt-get install python3-dev; Python_EXECUTABLE=${Python_EXECUTABLE})")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(${_dsp_python_missing} "Python bindings skipped: pybind11 not found (apt-get install pybind11-dev)")
  return()
endif()

set(DSP_PYTHON_OUTPUT_DIR "${PROJECT_BINARY_DIR}/python/dsp" CACHE PATH
    "Directory of the built Python package dsp (the module and the package files)")

pybind11_add_module(dsp_python MODULE
  src/module.cpp
  src/grid.cpp
  src/planner.cpp
)
target_link_libraries(dsp_python PRIVATE dsp::core dsp::io)
target_compile_options(dsp_python PRIVATE ${DSP_WARNINGS})
target_compile_definitions(dsp_python PRIVATE DSP_VERSION="${PROJECT_VERSION}")
set_target_properties(dsp_python PROPERTIES OUTPUT_NAME _dsp
  LIBRARY_OUTPUT_DIRECTORY "${DSP_PYTHON_OUTPUT_DIR}")

# The pure-Python side of the package next to the module (the stubs and py.typed included).
set(_dsp_python_files __init__.py _dsp.pyi py.typed)
set(_dsp_python_copies "")
foreach(f IN LISTS _dsp_python_files)
  add_custom_command(OUTPUT "${DSP_PYTHON_OUTPUT_DIR}/${f}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${CMAKE_CURRENT_SOURCE_DIR}/dsp/${f}"
            "${DSP_PYTHON_OUTPUT_DIR}/${f}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/dsp/${f}" VERBATIM)
  list(APPEND _dsp_python_copies "${DSP_PYTHON_OUTPUT_DIR}/${f}")
endforeach()
add_custom_target(dsp_python_files ALL DEPENDS ${_dsp_python_copies})
add_dependencies(dsp_python dsp_python_files)

set(DSP_PYTHON_EXECUTABLE "${Python_EXECUTABLE}" PARENT_SCOPE)
set(DSP_PYTHON_PATH "${DSP_PYTHON_OUTPUT_DIR}/.." PARENT_SCOPE)
message(STATUS "Python bindings: building the module dsp for ${Python_EXECUTABLE} "
               "(Python ${Python_VERSION}, pybind11 ${pybind11_VERSION})")
