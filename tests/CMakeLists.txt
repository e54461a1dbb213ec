find_package(GTest REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
include(GoogleTest)

# dsp_add_test(<name> <labels> <sources...>): one gtest executable per area; its tests are
# registered with CTest one by one.
function(dsp_add_test name labels)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${DSP_TEST_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    DSP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    DSP_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  target_compile_options(${name} PRIVATE ${DSP_WARNINGS})
  gtest_discover_tests(${name} PROPERTIES LABELS "${labels}" DISCOVERY_TIMEOUT 60)
endfunction()

# Unit tests of the core and property (oracle) tests: dsp::core only.
set(DSP_TEST_LIBS dsp::core)
dsp_add_test(dsp_core_tests "unit"
  core/geometry_test.cpp
  core/cost_model_test.cpp
  core/planner_test.cpp
  core/cost_layer_test.cpp
  core/heuristic_test.cpp
  core/dstar_lite_test.cpp
  core/forward_bound_test.cpp
  core/smooth_test.cpp
)
# The planner's parts (src/detail) are tested directly.
target_include_directories(dsp_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
# Allocation failures: replaces the global operator new, so it is an executable of its own.
dsp_add_test(dsp_oom_tests "unit" core/out_of_memory_test.cpp)
dsp_add_test(dsp_property_tests "property"
  property/risk_bruteforce_test.cpp
  property/dijkstra_oracle_test.cpp
  property/incremental_test.cpp
  property/map_update_test.cpp
  property/crossing_bound_test.cpp
  property/smooth_property_test.cpp
)

# Readers, benchmark data and the command-line program.
set(DSP_TEST_LIBS dsp::core dsp::io)
dsp_add_test(dsp_io_tests "unit"
  io/map_reader_test.cpp
  io/movingai_test.cpp
  io/octomap_reader_test.cpp
  io/octomap_decoder_test.cpp
  io/ros_map_test.cpp
  io/scenario_test.cpp
  io/updates_test.cpp
  io/render_test.cpp
  io/fuzz_regression_test.cpp
)
# The simulated sensor and missions: dsp::sim (and dsp::io for shipped maps).
set(DSP_TEST_LIBS dsp::core dsp::sim dsp::io)
dsp_add_test(dsp_sim_tests "unit"
  sim/sensor_test.cpp
  sim/mission_test.cpp
  sim/soak_test.cpp
)
set(DSP_TEST_LIBS dsp::core dsp::io)
# Replanning on the shipped real maps (the regression case of the replan blow-up).
dsp_add_test(dsp_replan_tests "integration"
  integration/replan_regression_test.cpp
)
# Every published Moving AI / Warframe optimum: the long run (label slow, not integration).
dsp_add_test(dsp_benchmark_data_tests "slow"
  integration/movingai_benchmark_test.cpp
)

if(DSP_BUILD_APP)
  dsp_add_test(dsp_cli_tests "integration" integration/cli_test.cpp integration/updates_cli_test.cpp integration/bad_input_test.cpp
  integration/render_cli_test.cpp integration/simulate_cli_test.cpp integration/smooth_cli_test.cpp)
  target_link_libraries(dsp_cli_tests PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(dsp_cli_tests PRIVATE DSP_BINARY="$<TARGET_FILE:dsp>")
  add_dependencies(dsp_cli_tests dsp)
endif()

# The OctoMap reader's tests compare against liboctomap directly and against the
# liboctomap-based reader (dsp_octomap_oracle, which brings liboctomap's headers and libraries);
# the fuzz regressions replay the OctoMap targets, which use it too.
target_link_libraries(dsp_io_tests PRIVATE dsp_octomap_oracle)
# The fuzz targets' seeds and kept crash inputs, replayed by io/fuzz_regression_test.cpp.
target_compile_definitions(dsp_io_tests PRIVATE DSP_FUZZ_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz")
# The render tests decode the PNGs they write with libpng.
find_package(PNG REQUIRED)
target_link_libraries(dsp_io_tests PRIVATE PNG::PNG)

# The Python package (tests/python, pytest under the bindings' interpreter, /usr/bin/python3 by
# default): one CTest test per file, run on the module built in <build>/python.
if(TARGET dsp_python)
  execute_process(COMMAND ${DSP_PYTHON_EXECUTABLE} -c "import numpy, pytest"
    RESULT_VARIABLE _dsp_pytest_missing OUTPUT_QUIET ERROR_QUIET)
  if(_dsp_pytest_missing)
    message(STATUS "Python tests skipped: ${DSP_PYTHON_EXECUTABLE} lacks numpy or pytest "
                   "(apt-get install python3-numpy python3-pytest)")
  else()
    set(_dsp_python_env
      "PYTHONPATH=${DSP_PYTHON_PATH}"
      "PYTHONDONTWRITEBYTECODE=1"
      "DSP_TEST_DATA_DIR=${CMAKE_CURRENT_SOURCE_DIR}/data")
    if(TARGET dsp)
      list(APPEND _dsp_python_env "DSP_BINARY=$<TARGET_FILE:dsp>")
    endif()
    foreach(pair IN ITEMS grid:unit errors:unit threads:unit docs:unit typing:integration incremental:property
                          smooth:integration
                          scenarios:integration)
      string(REPLACE ":" ";" pair "${pair}")
      list(GET pair 0 name)
      list(GET pair 1 label)
      add_test(NAME python.${name}
        COMMAND ${DSP_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${name}.py
        WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
      set_tests_properties(python.${name} PROPERTIES LABELS "${label};python"
        ENVIRONMENT "${_dsp_python_env}")
    endforeach()
    message(STATUS "Python tests: tests/python under ${DSP_PYTHON_EXECUTABLE} (label python)")
  endif()
endif()

# The ROS node's logic, without ROS (ros/dsp/include/dsp_node; cmake/dsp_ros.cmake).
if(TARGET dsp_node_logic)
  set(DSP_TEST_LIBS dsp::core dsp::io dsp_node_logic)
  dsp_add_test(dsp_node_logic_tests "unit" ros/node_logic_test.cpp)
endif()

# dsp_node against a real ROS master on loopback (ros/dsp/test): each class starts its own
# master and node. Needs ROS 1 (cmake/dsp_ros.cmake) and the dsp program (the oracle's plans).
if(DSP_ROS_FOUND AND DSP_BUILD_APP)
  foreach(_case Messages Grid2D Launch2D Odom2D Octomap3D)
    add_test(NAME ros_node.${_case}
      COMMAND ${PROJECT_SOURCE_DIR}/ros/dsp/test/run_with_master.sh ${DSP_ROS_BINARY_DIR}/devel
        /usr/bin/python3 ${PROJECT_SOURCE_DIR}/ros/dsp/test/node_test.py -v ${_case})
    set_tests_properties(ros_node.${_case} PROPERTIES LABELS "integration;ros" TIMEOUT 400
      ENVIRONMENT "DSP_CLI=$<TARGET_FILE:dsp>;DSP_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data")
  endforeach()
endif()
