# A tiny project that uses an installed dsp through find_package, as a user would.
cmake_minimum_required(VERSION 3.20)
project(dsp_consumer LANGUAGES CXX)
find_package(dsp REQUIRED)
add_executable(dsp_consumer main.cpp)
target_link_libraries(dsp_consumer PRIVATE dsp::core dsp::io)
