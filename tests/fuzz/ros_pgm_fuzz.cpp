// libFuzzer target for dsp::io::detail::parse_pgm: the PGM image of a ROS map (P5 and P2).
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(ros_pgm)
