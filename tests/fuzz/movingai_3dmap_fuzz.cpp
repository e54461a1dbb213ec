// libFuzzer target for dsp::io::detail::parse_movingai_3dmap: Warframe `.3dmap` voxel lists.
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(movingai_3dmap)
