add_executable(dsp_bench planner_bench.cpp)
target_link_libraries(dsp_bench PRIVATE dsp::core dsp::io benchmark::benchmark)
target_compile_definitions(dsp_bench PRIVATE DSP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_compile_options(dsp_bench PRIVATE ${DSP_WARNINGS})
