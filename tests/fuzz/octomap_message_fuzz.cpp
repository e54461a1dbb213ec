// libFuzzer target for dsp::io::decode_octomap_message: an octomap_msgs/Octomap body (a byte
// choosing encoding, tree type and resolution, then the node stream), checked against the
// liboctomap-based reader on the same stream.
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(octomap_message)
