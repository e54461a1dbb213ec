# The catkin package `dsp`: dsp_node and the service dsp/pathCost. It needs the dsp library
# (dsp::core, dsp::io): the project's build passes DSP_LIBRARY_DIR (its build tree's package); in
# a catkin workspace of your own, install dsp first and pass
# -DDSP_LIBRARY_DIR=<prefix>/lib/cmake/dsp.
cmake_minimum_required(VERSION 3.16)
project(dsp LANGUAGES C CXX)

# The library's CMake package is also called dsp, and catkin_package() writes this catkin
# package's own dspConfig.cmake into the devel space and points dsp_DIR at it: look for the
# library where DSP_LIBRARY_DIR says, on every configure.
set(DSP_LIBRARY_DIR "" CACHE PATH "Directory of the dsp library's dspConfig.cmake")
if(DSP_LIBRARY_DIR)
  set(dsp_DIR "${DSP_LIBRARY_DIR}" CACHE PATH "" FORCE)
endif()
find_package(dsp 0.1 CONFIG REQUIRED)
if(NOT TARGET dsp::core OR NOT TARGET dsp::io)
  message(FATAL_ERROR "dsp_DIR (${dsp_DIR}) is not the dsp library's package (no dsp::core and "
    "dsp::io targets): pass -DDSP_LIBRARY_DIR=<dsp install prefix>/lib/cmake/dsp")
endif()

find_package(catkin REQUIRED COMPONENTS message_generation roscpp std_msgs geometry_msgs
  nav_msgs visualization_msgs octomap_msgs)
add_service_files(FILES pathCost.srv)
generate_messages(DEPENDENCIES geometry_msgs nav_msgs std_msgs)
catkin_package(CATKIN_DEPENDS message_runtime roscpp std_msgs geometry_msgs nav_msgs
  visualization_msgs octomap_msgs)

# The node's logic: ROS-free, C++20 (the project's own build compiles and unit-tests the same
# files). Its dsp dependencies are private so that their C++20 does not reach the ROS layer.
find_package(Threads REQUIRED)
add_library(dsp_node_logic STATIC
  src/logic/params.cpp
  src/logic/map_convert.cpp
  src/logic/octomap_convert.cpp
  src/logic/replanner.cpp
  src/logic/worker.cpp
  src/logic/node.cpp
)
target_include_directories(dsp_node_logic PUBLIC include)
target_link_libraries(dsp_node_logic PRIVATE dsp::core dsp::io PUBLIC Threads::Threads)
set_target_properties(dsp_node_logic PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON
  POSITION_INDEPENDENT_CODE ON)

# The ROS layer (C++17: ROS 1's message headers do not compile as C++20): only
# dsp_node/node.hpp of the logic.
add_executable(dsp_node src/dsp_node.cpp src/ros_node.cpp)
set_target_properties(dsp_node PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_include_directories(dsp_node SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(dsp_node PRIVATE dsp_node_logic ${catkin_LIBRARIES})
add_dependencies(dsp_node ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})
target_compile_options(dsp_node PRIVATE -Wall -Wextra)

install(TARGETS dsp_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

