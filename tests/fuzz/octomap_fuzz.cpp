// libFuzzer target for dsp::io::detail::parse_octomap: OctoMap `.bt` and `.ot` bytes
// (pre-validated, then liboctomap).
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(octomap)
