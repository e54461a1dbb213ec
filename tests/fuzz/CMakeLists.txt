# libFuzzer targets for the readers of dsp::io (DSP_BUILD_FUZZ=ON, clang only; see the top-level
# CMakeLists.txt for the sanitizer flags). scripts/fuzz.sh builds and runs them. The bodies live
# in fuzz_targets.hpp, which tests/io/fuzz_regression_test.cpp replays in the normal build.
set(DSP_FUZZ_TARGETS
  movingai_map
  movingai_3dmap
  ros_yaml
  ros_pgm
  ros_map
  octomap
  octomap_message
  queries
  movingai_scen
  movingai_3dscen
  updates
  path_lines
)
foreach(target IN LISTS DSP_FUZZ_TARGETS)
  add_executable(${target}_fuzz ${target}_fuzz.cpp)
  # dsp_octomap_oracle: the OctoMap targets check the decoder against it (fuzz_targets.hpp).
  target_link_libraries(${target}_fuzz PRIVATE dsp::io dsp_octomap_oracle)
  target_compile_options(${target}_fuzz PRIVATE ${DSP_WARNINGS})
  target_link_options(${target}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
# `cmake --build build-fuzz --target dsp_fuzz` builds them all.
add_custom_target(dsp_fuzz)
foreach(target IN LISTS DSP_FUZZ_TARGETS)
  add_dependencies(dsp_fuzz ${target}_fuzz)
endforeach()
