// libFuzzer target for dsp::io::detail::parse_movingai_3dscen: Warframe `.3dscen` files.
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(movingai_3dscen)
