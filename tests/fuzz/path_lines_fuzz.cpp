// libFuzzer target for dsp::io::detail::parse_path_lines: the JSON lines of `dsp plan --output
// json`.
#include "fuzz_targets.hpp"

DSP_FUZZ_TARGET(path_lines)
