// The update file of `dsp plan --updates`: batches of changed cells.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "dsp/geometry.hpp"
#include "dsp/io/result.hpp"
#include "dsp/planner.hpp"

namespace dsp::io {

/// The changes of one stage, in file order (a later line for the same cell wins).
using UpdateBatch = std::vector<CellUpdate>;

/// Reads an update file. Format: one change per line, `x y state` on a 2D map or `x y z state` on
/// a 3D map, with integer cell indices and state `free`, `unknown` or `occupied`; a line `---`
/// ends a batch (a `---` at the very end of the file does not start another, empty one). Blank
/// lines and lines starting with `#` are ignored; LF and CRLF line ends read alike. Every cell
/// is checked against `geometry`: a cell outside the map, a wrong number of fields or an unknown
/// state is an error "path: line N: ...". A file with no changes at all gives one empty batch
/// per `---` separated part, or none when it is empty.
[[nodiscard]] Result<std::vector<UpdateBatch>> read_updates(const std::string& path,
                                                            const GridGeometry& geometry);

/// read_updates() on text held in memory; `name` stands for the file in messages.
[[nodiscard]] Result<std::vector<UpdateBatch>> parse_updates(std::string_view text,
                                                             const std::string& name,
                                                             const GridGeometry& geometry);

}  // namespace dsp::io
