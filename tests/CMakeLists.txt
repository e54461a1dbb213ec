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
  core/robot_radius_test.cpp
  core/planner_test.cpp
  core/race_test.cpp
  core/cost_layer_test.cpp
  core/heuristic_test.cpp
  core/dstar_lite_test.cpp
  core/forward_bound_test.cpp
  core/region_bound_test.cpp
  core/smooth_test.cpp
  core/code_blocks_test.cpp
  core/block_array_test.cpp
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
  property/block_storage_test.cpp
  property/large_box_test.cpp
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
  io/html_test.cpp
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
  integration/render_cli_test.cpp integration/simulate_cli_test.cpp integration/smooth_cli_test.cpp
  integration/html_cli_test.cpp integration/progress_cli_test.cpp)
  # util: forkpty, the terminal of the progress line's test.
  target_link_libraries(dsp_cli_tests PRIVATE nlohmann_json::nlohmann_json util)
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
# The HTML page's tests read its JSON data.
target_link_libraries(dsp_io_tests PRIVATE nlohmann_json::nlohmann_json)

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
  foreach(_case Messages Grid2D Launch2D Radius2D Odom2D Octomap3D)
    add_test(NAME ros_node.${_case}
      COMMAND ${PROJECT_SOURCE_DIR}/ros/dsp/test/run_with_master.sh ${DSP_ROS_BINARY_DIR}/devel
        /usr/bin/python3 ${PROJECT_SOURCE_DIR}/ros/dsp/test/node_test.py -v ${_case})
    set_tests_properties(ros_node.${_case} PROPERTIES LABELS "integration;ros" TIMEOUT 400
      ENVIRONMENT "DSP_CLI=$<TARGET_FILE:dsp>;DSP_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data")
  endforeach()
endif()

# The HTML page in a real browser (tests/browser/page_test.mjs): node's test runner drives Debian's
# chromium, headless with WebGL in SwiftShader, through playwright-core (`npm ci` in
# tests/browser). AUTO registers the tests when node, chromium and tests/browser/node_modules are
# there and says why not otherwise; ON (CI) makes their absence an error; OFF skips them.
set(DSP_BROWSER_TESTS AUTO CACHE STRING "The browser tests of the HTML page: AUTO, ON or OFF")
if(DSP_BUILD_APP AND NOT DSP_BROWSER_TESTS STREQUAL "OFF")
  find_program(DSP_NODEJS node)
  find_program(DSP_CHROMIUM NAMES chromium chromium-browser)
  set(_dsp_browser_missing)
  if(NOT DSP_NODEJS)
    list(APPEND _dsp_browser_missing "node (apt-get install nodejs npm)")
  endif()
  if(NOT DSP_CHROMIUM)
    list(APPEND _dsp_browser_missing "chromium (apt-get install chromium)")
  endif()
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/browser/node_modules/playwright-core/package.json)
    list(APPEND _dsp_browser_missing "playwright-core (cd tests/browser && npm ci)")
  endif()
  if(_dsp_browser_missing)
    list(JOIN _dsp_browser_missing ", " _dsp_browser_missing)
    if(DSP_BROWSER_TESTS STREQUAL "ON")
      message(FATAL_ERROR "DSP_BROWSER_TESTS=ON but missing: ${_dsp_browser_missing}")
    endif()
    message(STATUS "Browser tests skipped: missing ${_dsp_browser_missing}")
  else()
    add_test(NAME browser.page
      COMMAND ${DSP_NODEJS} --test --test-concurrency=1 ${CMAKE_CURRENT_SOURCE_DIR}/browser/page_test.mjs
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/browser)
    # SwiftShader draws on the CPU: alone, so that the other tests do not slow it past its timeout.
    set_tests_properties(browser.page PROPERTIES LABELS "integration;browser" TIMEOUT 1200
      RUN_SERIAL TRUE
      ENVIRONMENT "DSP_BINARY=$<TARGET_FILE:dsp>;DSP_TEST_DATA_DIR=${CMAKE_CURRENT_SOURCE_DIR}/data;DSP_EXAMPLES_DIR=${PROJECT_SOURCE_DIR}/examples;DSP_CHROMIUM=${DSP_CHROMIUM};DSP_SCREENSHOT_DIR=${PROJECT_BINARY_DIR}/browser-screenshots")
    # The three.js built into the page is the pinned npm package's file, byte for byte.
    add_test(NAME browser.three_is_the_pinned_npm_file
      COMMAND ${CMAKE_COMMAND} -E compare_files
        ${PROJECT_SOURCE_DIR}/third_party/three/three.min.js
        ${CMAKE_CURRENT_SOURCE_DIR}/browser/node_modules/three/build/three.min.js)
    set_tests_properties(browser.three_is_the_pinned_npm_file PROPERTIES LABELS "unit;browser")
    message(STATUS "Browser tests: tests/browser in ${DSP_CHROMIUM} (label browser)")
    # bench/ registers the mine's page (tests/browser/mine_test.mjs), which needs dsp_mine_gen.
    set_property(GLOBAL PROPERTY DSP_BROWSER_TESTS_ON TRUE)
  endif()
elseif(DSP_BUILD_APP)
  message(STATUS "Browser tests skipped: DSP_BROWSER_TESTS is OFF")
endif()
