// The search's vertex numbering: a cell of the cost layer's padded box is the vertex
// x + px (y + py z) of its padded coordinates (detail/cost_layer.hpp). 64 bits, so that a box
// may hold more than 2^32 cells (a mine at 0.1 m: 7.5 G); GridGeometry::valid() bounds the box.
#pragma once

#include <cstdint>

namespace dsp::detail {

using Vertex = std::uint64_t;

}  // namespace dsp::detail
