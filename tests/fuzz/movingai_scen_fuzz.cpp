// libFuzzer target for dsp::io::detail::parse_movingai_scen: Moving AI `.scen` files.
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(movingai_scen)
