find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_executable(dsp
  main.cpp
  cli.cpp
  info_command.cpp
  plan_command.cpp
  picture.cpp
  progress.cpp
  render_command.cpp
  simulate_command.cpp
)
target_link_libraries(dsp PRIVATE dsp::core dsp::sim dsp::io CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(dsp PRIVATE ${DSP_WARNINGS})
target_compile_definitions(dsp PRIVATE DSP_VERSION="${PROJECT_VERSION}")
# The program lands at the top of the build tree: build/dsp.
set_target_properties(dsp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
if(DSP_INSTALL)
  install(TARGETS dsp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
