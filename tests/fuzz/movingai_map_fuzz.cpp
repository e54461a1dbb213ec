// libFuzzer target for dsp::io::detail::parse_movingai_map: Moving AI 2D `.map` text.
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(movingai_map)
