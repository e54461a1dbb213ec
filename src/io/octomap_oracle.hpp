// The OctoMap reader dsp had before its own decoder: liboctomap builds the tree, its leaves are
// walked into the grid. Kept as the oracle of the decoder (src/io/octomap_reader.cpp) in the
// tests, the fuzz targets and the benchmarks; built as the library dsp_octomap_oracle (not part
// of dsp::io, not installed), which links liboctomap.
#pragma once

#include <string>
#include <string_view>

#include "dsp/grid.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/result.hpp"

namespace dsp::io::detail {

/// An OctoMap `.bt` or `.ot` file held in `bytes`, read by liboctomap, with the contract of
/// parse_octomap() (src/io/parse.hpp): the header and node stream are checked before liboctomap
/// sees them, errors are one line starting with `name`, nothing is printed (liboctomap's
/// std::cerr output is captured while it reads, so calls are serialised). Costs a copy of the
/// bytes and liboctomap's pointer tree on top of the grid.
[[nodiscard]] Result<OccupancyGrid> parse_octomap_with_liboctomap(std::string_view bytes,
                                                                  const std::string& name,
                                                                  const ReadOptions& options = {});

}  // namespace dsp::io::detail
