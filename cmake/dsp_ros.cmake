# The ROS 1 node (ros/): its ROS-free logic is a library of this build (unit-tested without ROS);
# the catkin packages build as a nested catkin workspace in <build>/ros when ROS 1 is found, so
# `cmake --build build` also builds build/ros/devel/lib/dsp/dsp_node.

# ---- the node's logic, ROS-free ----------------------------------------------------------------
find_package(Threads REQUIRED)
add_library(dsp_node_logic STATIC
  ros/dsp/src/logic/params.cpp
  ros/dsp/src/logic/map_convert.cpp
  ros/dsp/src/logic/octomap_convert.cpp
  ros/dsp/src/logic/replanner.cpp
  ros/dsp/src/logic/worker.cpp
  ros/dsp/src/logic/node.cpp
)
target_include_directories(dsp_node_logic PUBLIC ${PROJECT_SOURCE_DIR}/ros/dsp/include)
target_link_libraries(dsp_node_logic PUBLIC dsp::core dsp::io Threads::Threads)
target_compile_options(dsp_node_logic PRIVATE ${DSP_WARNINGS})

# ---- the catkin workspace ----------------------------------------------------------------------
option(DSP_BUILD_ROS_PACKAGES "Build ros/'s catkin packages (when ROS 1 is found)" ON)
if(NOT DSP_BUILD_ROS_PACKAGES)
  message(STATUS "ros/ (dsp_node) not built: DSP_BUILD_ROS_PACKAGES is OFF")
  return()
endif()
set(DSP_ROS_FOUND OFF)
set(_dsp_ros_missing "")
find_file(DSP_CATKIN_CONFIG catkinConfig.cmake
  PATHS /usr/share/catkin/cmake /opt/ros/noetic/share/catkin/cmake NO_DEFAULT_PATH)
if(NOT DSP_CATKIN_CONFIG)
  list(APPEND _dsp_ros_missing "catkin")
endif()
foreach(_header ros/ros.h std_msgs/String.h geometry_msgs/Point.h nav_msgs/Path.h
    nav_msgs/OccupancyGrid.h visualization_msgs/Marker.h)
  string(MAKE_C_IDENTIFIER "DSP_HAVE_${_header}" _var)
  find_path(${_var} ${_header} PATHS /opt/ros/noetic/include)
  if(NOT ${_var})
    list(APPEND _dsp_ros_missing "${_header}")
  endif()
endforeach()
find_program(DSP_GENMSG_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(DSP_ROSMASTER rosmaster)
if(NOT DSP_ROSMASTER)
  list(APPEND _dsp_ros_missing "rosmaster")
endif()
if(_dsp_ros_missing)
  string(REPLACE ";" ", " _dsp_ros_missing "${_dsp_ros_missing}")
  message(STATUS "ROS 1 not found (missing: ${_dsp_ros_missing}): ros/ (dsp_node) is not built; "
    "scripts/setup.sh installs Debian's ROS 1 packages")
  return()
endif()
set(DSP_ROS_FOUND ON)

# The dsp library for the nested build, from this build tree.
include(CMakePackageConfigHelpers)
set(_dsp_ros_config_dir ${PROJECT_BINARY_DIR}/dsp-build-config)
export(TARGETS dsp_core dsp_io NAMESPACE dsp:: FILE ${_dsp_ros_config_dir}/dspTargets.cmake)
file(WRITE ${_dsp_ros_config_dir}/dspConfig.cmake
  "# The dsp library of the build tree ${PROJECT_BINARY_DIR} (generated, for ros/).\n"
  "include(CMakeFindDependencyMacro)\n"
  "find_dependency(Threads)\n"
  "find_dependency(nlohmann_json 3)\nfind_dependency(PNG)\n"
  "include(\"\${CMAKE_CURRENT_LIST_DIR}/dspTargets.cmake\")\n")
write_basic_package_version_file(${_dsp_ros_config_dir}/dspConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)

include(ExternalProject)
set(DSP_ROS_BINARY_DIR ${PROJECT_BINARY_DIR}/ros)
set(DSP_NODE ${DSP_ROS_BINARY_DIR}/devel/lib/dsp/dsp_node)
set(DSP_NODE_TEST ${DSP_ROS_BINARY_DIR}/devel/lib/dsp/dsp_node_test)
ExternalProject_Add(dsp_ros
  SOURCE_DIR ${PROJECT_SOURCE_DIR}/ros
  BINARY_DIR ${DSP_ROS_BINARY_DIR}
  CMAKE_ARGS
    -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
    -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
    -DDSP_LIBRARY_DIR=${_dsp_ros_config_dir}
    -DPYTHON_EXECUTABLE=${DSP_GENMSG_PYTHON}
    -DCATKIN_ENABLE_TESTING=OFF
  BUILD_ALWAYS ON
  INSTALL_COMMAND ""
  DEPENDS dsp_core dsp_io
)
message(STATUS "ROS 1 found: ros/ builds in ${DSP_ROS_BINARY_DIR} (dsp_node: ${DSP_NODE})")
