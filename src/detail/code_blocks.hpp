// The cost layer's storage: its 16-bit codes in a BlockArray (include/dsp/block_array.hpp says
// how blocks are allocated, shared and read).
#pragma once

#include <cstdint>

#include "dsp/block_array.hpp"

namespace dsp::detail {

using CodeBlocks = BlockArray<std::uint16_t>;

}  // namespace dsp::detail
