cmake_minimum_required(VERSION 3.20)
project(dsp VERSION 0.1.0 DESCRIPTION "D*+ risk-aware path planner" LANGUAGES CXX)

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(DSP_IS_TOP_LEVEL ON)
else()
  set(DSP_IS_TOP_LEVEL OFF)
endif()

option(DSP_BUILD_IO "Build dsp::io (map readers and writers; needs libpng-dev, nlohmann-json3-dev)" ON)
option(DSP_BUILD_APP "Build the dsp command-line program" ${DSP_IS_TOP_LEVEL})
option(DSP_BUILD_TESTS "Build the tests" ${DSP_IS_TOP_LEVEL})
option(DSP_BUILD_BENCH "Build the benchmarks" ${DSP_IS_TOP_LEVEL})
option(DSP_INSTALL "Generate the install target" ${DSP_IS_TOP_LEVEL})
option(DSP_BUILD_PYTHON "Build the Python module dsp (bindings/python; needs pybind11-dev, python3-dev)"
  ${DSP_IS_TOP_LEVEL})
option(DSP_BUILD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; instruments everything)" OFF)
option(DSP_BUILD_ROS "Build the ROS 1 node of ros/ (its catkin packages when ROS 1 is found)"
  ${DSP_IS_TOP_LEVEL})

# The storage blocks' sides (include/dsp/block_array.hpp): 8^3 cells in 3D, 16^2 in 2D. Other
# values build the same planner with other blocks, for measuring the choice
# (docs/design/block-storage.md, "Block size"); every target that includes dsp's headers gets the
# same values (PUBLIC below).
set(DSP_BLOCK_BITS_3D 3 CACHE STRING "log2 of a 3D storage block's side, 1 to 5 (3: 8^3 cells)")
set(DSP_BLOCK_BITS_2D 4 CACHE STRING "log2 of a 2D storage block's side, 1 to 7 (4: 16^2 cells)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(DSP_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# ---- fuzzing: every target of this build is instrumented for libFuzzer, ASan and UBSan ---------
if(DSP_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DSP_BUILD_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
      "configure a fresh build directory with -DCMAKE_CXX_COMPILER=clang++ (see scripts/fuzz.sh)")
  endif()
  if(NOT DSP_BUILD_IO)
    message(FATAL_ERROR "DSP_BUILD_FUZZ needs DSP_BUILD_IO (the fuzz targets exercise dsp::io)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- dsp::core: the planner, standard library only -------------------------------------------
add_library(dsp_core
  src/cost_model.cpp
  src/geometry.cpp
  src/grid.cpp
  src/planner.cpp
  src/smooth.cpp
  src/detail/cost_layer.cpp
  src/detail/dstar_lite.cpp
  src/detail/heuristic.cpp
  src/detail/race.cpp
  src/detail/region_bound.cpp
  src/status.cpp
)
add_library(dsp::core ALIAS dsp_core)
# std::thread for RaceOptions::parallel.
find_package(Threads REQUIRED)
target_link_libraries(dsp_core PUBLIC Threads::Threads)
target_compile_features(dsp_core PUBLIC cxx_std_20)
target_include_directories(dsp_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# The planner's parts (src/detail/*.hpp) include each other as "detail/...".
target_include_directories(dsp_core PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(dsp_core PRIVATE ${DSP_WARNINGS})
target_compile_definitions(dsp_core PUBLIC DSP_BLOCK_BITS_3D=${DSP_BLOCK_BITS_3D}
  DSP_BLOCK_BITS_2D=${DSP_BLOCK_BITS_2D})
set_target_properties(dsp_core PROPERTIES EXPORT_NAME core OUTPUT_NAME dsp_core
  POSITION_INDEPENDENT_CODE ON)

# ---- dsp::sim: the simulated sensor and robot mission (core only, no files) ------------------
add_library(dsp_sim
  src/sim/sensor.cpp
  src/sim/mission.cpp
)
add_library(dsp::sim ALIAS dsp_sim)
target_link_libraries(dsp_sim PUBLIC dsp::core)
target_compile_options(dsp_sim PRIVATE ${DSP_WARNINGS})
set_target_properties(dsp_sim PROPERTIES EXPORT_NAME sim OUTPUT_NAME dsp_sim
  POSITION_INDEPENDENT_CODE ON)

# ---- dsp::io: readers and writers ------------------------------------------------------------
if(DSP_BUILD_IO)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(PNG REQUIRED)
  add_library(dsp_io
    src/io/map_reader.cpp
    src/io/movingai.cpp
    src/io/octomap_format.cpp
    src/io/octomap_reader.cpp
    src/io/path_reader.cpp
    src/io/html.cpp
    src/io/html_layers.cpp
    src/io/path_writer.cpp
    src/io/png_writer.cpp
    src/io/render.cpp
    src/io/ros_map.cpp
    src/io/scenario.cpp
    src/io/text_util.cpp
    src/io/updates.cpp
  )
  add_library(dsp::io ALIAS dsp_io)
  # The HTML page's parts, built in: three.js (vendored from npm's three@0.159.0, see
  # third_party/three/README.md) and the viewer of src/io/html/.
  set(_dsp_html_assets
    kThreeJs=${PROJECT_SOURCE_DIR}/third_party/three/three.min.js
    kViewerJs=${PROJECT_SOURCE_DIR}/src/io/html/viewer.js
    kViewerCss=${PROJECT_SOURCE_DIR}/src/io/html/viewer.css
    kViewerBody=${PROJECT_SOURCE_DIR}/src/io/html/viewer.html)
  set(_dsp_html_files)
  foreach(_entry IN LISTS _dsp_html_assets)
    string(REGEX REPLACE "^[^=]*=" "" _file "${_entry}")
    list(APPEND _dsp_html_files ${_file})
  endforeach()
  list(JOIN _dsp_html_assets "|" _dsp_html_entries)
  add_custom_command(
    OUTPUT ${PROJECT_BINARY_DIR}/generated/html_assets.cpp
    COMMAND ${CMAKE_COMMAND} -DOUT=${PROJECT_BINARY_DIR}/generated/html_assets.cpp
            -DNAMESPACE=dsp::io::detail "-DENTRIES=${_dsp_html_entries}"
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    DEPENDS ${_dsp_html_files} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    COMMENT "Embedding three.js and the HTML viewer"
    VERBATIM)
  target_sources(dsp_io PRIVATE ${PROJECT_BINARY_DIR}/generated/html_assets.cpp)
  # One string literal per file, far longer than the 65536 characters ISO C++ promises.
  set_source_files_properties(${PROJECT_BINARY_DIR}/generated/html_assets.cpp PROPERTIES
    COMPILE_OPTIONS -Wno-overlength-strings)
  target_link_libraries(dsp_io PUBLIC dsp::core PRIVATE nlohmann_json::nlohmann_json)
  target_link_libraries(dsp_io PRIVATE PNG::PNG)
  target_compile_options(dsp_io PRIVATE ${DSP_WARNINGS})
  set_target_properties(dsp_io PROPERTIES EXPORT_NAME io OUTPUT_NAME dsp_io
    POSITION_INDEPENDENT_CODE ON)

  # The OctoMap reader dsp had before its own decoder, on liboctomap: the decoder's oracle in the
  # tests, the fuzz targets and the benchmarks. Not part of dsp::io, not installed.
  if(DSP_BUILD_TESTS OR DSP_BUILD_BENCH OR DSP_BUILD_FUZZ)
    find_package(octomap REQUIRED)
    add_library(dsp_octomap_oracle STATIC src/io/octomap_oracle.cpp)
    target_link_libraries(dsp_octomap_oracle PUBLIC dsp::io)
    # Debian's octomap-config.cmake exports plain variables, not targets. Public: the tests and
    # benchmarks that use the oracle build trees with liboctomap themselves.
    target_include_directories(dsp_octomap_oracle SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
    target_link_libraries(dsp_octomap_oracle PUBLIC ${OCTOMAP_LIBRARIES})
    target_compile_options(dsp_octomap_oracle PRIVATE ${DSP_WARNINGS})
  endif()
endif()

# ---- the command-line program ----------------------------------------------------------------
if(DSP_BUILD_APP)
  if(NOT DSP_BUILD_IO)
    message(FATAL_ERROR "DSP_BUILD_APP needs DSP_BUILD_IO")
  endif()
  add_subdirectory(apps/dsp)
endif()

# ---- the Python bindings: skipped with a message when pybind11 or Python is missing ----------
if(DSP_BUILD_PYTHON AND NOT DSP_BUILD_FUZZ)
  if(NOT DSP_BUILD_IO)
    message(FATAL_ERROR "DSP_BUILD_PYTHON needs DSP_BUILD_IO (dsp.read_map)")
  endif()
  add_subdirectory(bindings/python)
endif()

# ---- the ROS 1 node: its ROS-free logic, and ros/'s catkin packages when ROS 1 is found -------
if(DSP_BUILD_ROS AND DSP_BUILD_IO AND NOT DSP_BUILD_FUZZ)
  include(cmake/dsp_ros.cmake)
endif()

if(DSP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(DSP_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(DSP_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: bench/ skipped (apt-get install libbenchmark-dev)")
  endif()
endif()

if(DSP_INSTALL)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  set(_dsp_targets dsp_core dsp_sim)
  if(DSP_BUILD_IO)
    list(APPEND _dsp_targets dsp_io)
  endif()
  install(TARGETS ${_dsp_targets} EXPORT dspTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/dsp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT dspTargets NAMESPACE dsp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dsp)
  set(DSP_CONFIG_WITH_IO ${DSP_BUILD_IO})
  configure_package_config_file(cmake/dspConfig.cmake.in
    ${PROJECT_BINARY_DIR}/dspConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dsp)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/dspConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/dspConfig.cmake ${PROJECT_BINARY_DIR}/dspConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dsp)
endif()
