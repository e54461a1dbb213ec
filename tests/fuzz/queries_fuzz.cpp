// libFuzzer target for dsp::io::detail::parse_queries: plain query lists.
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(queries)
