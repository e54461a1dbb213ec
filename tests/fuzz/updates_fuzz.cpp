// libFuzzer target for dsp::io::parse_updates: update files, against a 2D and a 3D map.
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(updates)
