// libFuzzer target for dsp::io::detail::parse_octomap: OctoMap `.bt` and `.ot` bytes through the
// decoder, checked against the liboctomap-based reader (parse_octomap_with_liboctomap).
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(octomap)
