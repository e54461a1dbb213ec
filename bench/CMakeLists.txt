add_executable(dsp_bench planner_bench.cpp)
target_link_libraries(dsp_bench PRIVATE dsp::core dsp::io benchmark::benchmark)
target_compile_definitions(dsp_bench PRIVATE DSP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_compile_options(dsp_bench PRIVATE ${DSP_WARNINGS})

# The scenario runner: Moving AI / Warframe scenarios, OctoMaps and update batches, with a textbook
# A* as the yardstick (bench/textbook_astar.hpp). `dsp_scenarios --suite quick` is CI's smoke test.
find_package(nlohmann_json 3 REQUIRED)
add_executable(dsp_scenarios scenario_runner.cpp)
target_link_libraries(dsp_scenarios PRIVATE dsp::core dsp::io nlohmann_json::nlohmann_json)
target_compile_definitions(dsp_scenarios PRIVATE DSP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_compile_options(dsp_scenarios PRIVATE ${DSP_WARNINGS})
if(DSP_BUILD_TESTS)
  add_test(NAME ScenarioRunner.QuickSuite COMMAND dsp_scenarios --suite quick)
  set_tests_properties(ScenarioRunner.QuickSuite PROPERTIES LABELS "integration")
endif()

# The stress campaign: thousands of incremental replans (OctoMaps, ROS maps, random maps with
# unknown space), each checked against a fresh search and the textbook A* on the same map.
# `dsp_stress --quick` is a few minutes; `dsp_stress --minutes M` the long run.
find_package(CLI11 REQUIRED)
add_executable(dsp_stress stress_campaign.cpp)
target_link_libraries(dsp_stress PRIVATE dsp::core dsp::io CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(dsp_stress PRIVATE DSP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_compile_options(dsp_stress PRIVATE ${DSP_WARNINGS})
if(DSP_BUILD_TESTS)
  add_test(NAME StressCampaign.Quick COMMAND dsp_stress --quick)
  set_tests_properties(StressCampaign.Quick PROPERTIES LABELS "stress" TIMEOUT 900)
endif()

# Reading OctoMaps: dsp's decoder against liboctomap's readBinary()/read() on the same files, in
# one run (BENCHMARKS.md, "Reading OctoMaps").
add_executable(dsp_octomap_read octomap_read_bench.cpp)
target_link_libraries(dsp_octomap_read PRIVATE dsp::core dsp::io dsp_octomap_oracle)
target_compile_definitions(dsp_octomap_read PRIVATE DSP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_compile_options(dsp_octomap_read PRIVATE ${DSP_WARNINGS})

# The smoother over the shipped maps' scenarios: cost violations, length gain,
# waypoints, time against the plan, Theta* as the any-angle yardstick. `--quick` is CI's smoke.
add_executable(dsp_smooth_bench smooth_bench.cpp)
target_link_libraries(dsp_smooth_bench PRIVATE dsp::core dsp::io)
target_compile_definitions(dsp_smooth_bench PRIVATE DSP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_compile_options(dsp_smooth_bench PRIVATE ${DSP_WARNINGS})
if(DSP_BUILD_TESTS)
  add_test(NAME SmoothBench.Quick COMMAND dsp_smooth_bench --quick)
  set_tests_properties(SmoothBench.Quick PROPERTIES LABELS "integration")
endif()

# The ROS node's map-to-path latency against the released node's rebuild (ROS-free:
# the node's logic, dsp_node_logic).
if(TARGET dsp_node_logic)
  add_executable(dsp_ros_node_bench ros_node_bench.cpp)
  # liboctomap (through the oracle target) writes the changed trees.
  target_link_libraries(dsp_ros_node_bench PRIVATE dsp::core dsp::io dsp_node_logic
    dsp_octomap_oracle)
  target_compile_definitions(dsp_ros_node_bench PRIVATE
    DSP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  target_compile_options(dsp_ros_node_bench PRIVATE ${DSP_WARNINGS})

  # The node's logic on a growing mine stream at 1 Hz (the target: follows every message,
  # memory within 20% of `dsp plan` on the same map). liboctomap (through the oracle target)
  # writes the messages in a forked child, untimed.
  add_executable(dsp_ros_stream_bench ros_stream_bench.cpp)
  target_link_libraries(dsp_ros_stream_bench PRIVATE dsp::core dsp::io dsp_node_logic
    dsp_octomap_oracle nlohmann_json::nlohmann_json)
  target_compile_options(dsp_ros_stream_bench PRIVATE ${DSP_WARNINGS})
endif()

# First plans timed query by query against the textbook A* on every shipped real map:
# per-map quantiles of dsp's time and of the per-query ratio dsp / A*, the worst queries, the
# repro's fixed queries. Public API only. `dsp_latency --quick` is CI's smoke run.
add_executable(dsp_latency latency_bench.cpp)
target_link_libraries(dsp_latency PRIVATE dsp::core dsp::io CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(dsp_latency PRIVATE DSP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_compile_options(dsp_latency PRIVATE ${DSP_WARNINGS})
if(DSP_BUILD_TESTS)
  add_test(NAME Latency.Quick COMMAND dsp_latency --quick)
  set_tests_properties(Latency.Quick PROPERTIES LABELS "integration")
endif()

# The synthetic mine (mine-scale maps): an OctoMap .bt written with liboctomap (linked
# here directly, as dsp_octomap_oracle does; bench and tests only), its queries and updates.
# scripts/mine_bench.py runs it and dsp on the mine at 0.4, 0.2 and 0.1 m (BENCHMARKS.md).
# The geometry of each layout in its own file (bench/mine_layout.hpp); mine_gen.cpp writes them.
add_executable(dsp_mine_gen mine_gen.cpp mine_layout_lattice.cpp mine_layout_irregular.cpp)
target_include_directories(dsp_mine_gen SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(dsp_mine_gen PRIVATE ${OCTOMAP_LIBRARIES} CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_options(dsp_mine_gen PRIVATE ${DSP_WARNINGS})
if(DSP_BUILD_TESTS AND TARGET dsp)
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_Interpreter_FOUND)
    # A tiny mine of each layout (lattice, irregular) at 0.8 and 0.4 m, the program against
    # itself (the --compare path): fails on a count that differs from the generator's, a query
    # without a path, or costs that differ.
    add_test(NAME MineBench.Quick
      COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/mine_bench.py --quick
              --dsp $<TARGET_FILE:dsp> --compare $<TARGET_FILE:dsp> --names dsp,again
              --gen $<TARGET_FILE:dsp_mine_gen> --cache ${CMAKE_CURRENT_BINARY_DIR}/mines-quick)
    set_tests_properties(MineBench.Quick PROPERTIES LABELS "integration" TIMEOUT 300)
    # The generator is deterministic: each layout's tiny mine twice gives the same bytes (the
    # .json but its timings), another seed another map.
    add_test(NAME MineGen.Deterministic
      COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/mine_bench.py --determinism
              --gen $<TARGET_FILE:dsp_mine_gen>)
    set_tests_properties(MineGen.Deterministic PROPERTIES LABELS "integration" TIMEOUT 120)
  endif()
  # The page of the 0.4 m mine in headless chromium (tests/browser/mine_test.mjs): merged under
  # the caps, and the path inside the drifts visible through their walls.
  get_property(_dsp_browser_on GLOBAL PROPERTY DSP_BROWSER_TESTS_ON)
  if(_dsp_browser_on)
    add_test(NAME browser.mine
      COMMAND ${DSP_NODEJS} --test --test-concurrency=1 ${PROJECT_SOURCE_DIR}/tests/browser/mine_test.mjs
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tests/browser)
    set_tests_properties(browser.mine PROPERTIES LABELS "integration;browser" TIMEOUT 1200
      RUN_SERIAL TRUE
      ENVIRONMENT "DSP_BINARY=$<TARGET_FILE:dsp>;DSP_MINE_GEN=$<TARGET_FILE:dsp_mine_gen>;DSP_CHROMIUM=${DSP_CHROMIUM};DSP_SCREENSHOT_DIR=${PROJECT_BINARY_DIR}/browser-screenshots")
  endif()
endif()

# A changed map message to a new path on the mine (the target: 1% of the mapped blocks
# changed, <= 1/20 of read + build + fresh plan): the fresh pipeline on M' against decode +
# update_map + replan on a planner that planned on M, interleaved, costs checked equal. liboctomap
# (linked directly, as dsp_mine_gen does) writes M' in a forked child, untimed.
add_executable(dsp_map_message map_message_bench.cpp)
target_include_directories(dsp_map_message SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(dsp_map_message PRIVATE dsp::core dsp::io ${OCTOMAP_LIBRARIES})
target_compile_options(dsp_map_message PRIVATE ${DSP_WARNINGS})

# Unbounded maps: Planner::grow_to_include into unknown space after a plan, timed, the replan's
# cost checked against a fresh planner on the grown grid.
add_executable(dsp_grow_bench grow_bench.cpp)
target_link_libraries(dsp_grow_bench PRIVATE dsp::core dsp::io)
target_compile_options(dsp_grow_bench PRIVATE ${DSP_WARNINGS})

# The robot radius's price at set-up: set_map with and without a radius, interleaved, medians.
add_executable(dsp_radius_bench radius_bench.cpp)
target_link_libraries(dsp_radius_bench PRIVATE dsp::core dsp::io)
target_compile_options(dsp_radius_bench PRIVATE ${DSP_WARNINGS})

# dsp's block storage against OpenVDB's trees on the same maps (docs/design/block-storage.md):
# build time, memory and the search's 3 x 3 x 3 reads. Only where OpenVDB is installed (Debian's
# libopenvdb-dev); CI has none. Found by hand: Debian's FindOpenVDB.cmake requires Boost
# iostreams' CMake files, which libopenvdb-dev does not pull in, and fails the configure without.
find_path(DSP_OPENVDB_INCLUDE_DIR openvdb/openvdb.h)
find_library(DSP_OPENVDB_LIBRARY openvdb)
find_package(TBB CONFIG QUIET)
if(DSP_OPENVDB_INCLUDE_DIR AND DSP_OPENVDB_LIBRARY AND TARGET TBB::tbb)
  message(STATUS "OpenVDB found: ${DSP_OPENVDB_LIBRARY} (dsp_openvdb_bench)")
  add_executable(dsp_openvdb_bench openvdb_bench.cpp)
  # The cost layer (src/detail) is reached directly, as the unit tests reach it.
  target_include_directories(dsp_openvdb_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_include_directories(dsp_openvdb_bench SYSTEM PRIVATE ${DSP_OPENVDB_INCLUDE_DIR}
    ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(dsp_openvdb_bench PRIVATE dsp::core dsp::io ${DSP_OPENVDB_LIBRARY}
    TBB::tbb ${OCTOMAP_LIBRARIES} CLI11::CLI11)
  target_compile_options(dsp_openvdb_bench PRIVATE ${DSP_WARNINGS})
else()
  message(STATUS "OpenVDB not found: dsp_openvdb_bench skipped (apt-get install libopenvdb-dev)")
endif()
