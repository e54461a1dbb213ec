// libFuzzer target for a whole ROS map: dsp::io::detail::parse_ros_yaml, then parse_pgm with the
// description it gave (the input is the yaml, a NUL byte, then the image).
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(ros_map)
