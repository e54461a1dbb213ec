// libFuzzer target for dsp::io::detail::parse_ros_yaml: the yaml of a ROS map_server map.
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(ros_yaml)
