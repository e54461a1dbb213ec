// Reader of the JSON lines written by `dsp plan --output json` (see path_writer.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "dsp/geometry.hpp"
#include "dsp/io/result.hpp"
#include "dsp/smooth.hpp"

namespace dsp::io {

/// One successful path of a JSON-lines file.
struct PathLine {
  std::size_t line = 0;  ///< 1-based line number in the file
  std::vector<Cell> cells;
  bool three_d = false;  ///< the cells were written as [x, y, z] (else [x, y], z = 0)
  /// The line's "smoothed" object (dsp plan --smooth): its "kind" and "cells_xyz" vertices in
  /// continuous cell units (z = 0.5 when written as [x, y]); empty without one (or null).
  std::string smoothed_kind;
  std::vector<GridPoint> smoothed;
  /// The line's "stage" (dsp plan --updates), a non-negative integer; -1 without one.
  std::int64_t stage = -1;
  /// The line's "query" (its index in the batch); -1 without one (or not a non-negative integer).
  std::int64_t query = -1;
  /// The line's "cost" and "length_m", and those of its "smoothed" object; NaN when absent.
  double cost = std::numeric_limits<double>::quiet_NaN();
  double length_m = std::numeric_limits<double>::quiet_NaN();
  double smoothed_cost = std::numeric_limits<double>::quiet_NaN();
  double smoothed_length_m = std::numeric_limits<double>::quiet_NaN();
};

/// The paths of a JSON-lines file, in file order. Each non-blank line must be a JSON object.
/// Objects without a "cells" key are ignored (other kinds of lines may share the file); an
/// object with "cells" needs a string "status", and only those with status "ok" are returned.
/// Their "cells" must be an array of [x, y] or [x, y, z] integer arrays (32-bit, one arity per
/// line); an empty array gives a PathLine without cells. Cells are not checked against any map.
/// An optional "smoothed" object needs a string "kind" and "cells_xyz", an array of finite
/// [x, y] or [x, y, z] numbers of the cells' arity. An optional "stage" must be an integer in
/// [0, 10^6] (or null); "query", "cost" and "length_m" are read when they are numbers.
/// Fails with "path: line N: ..." on the first bad line, or "path: ..." when the file cannot be
/// read.
[[nodiscard]] Result<std::vector<PathLine>> read_path_lines(const std::string& path);

}  // namespace dsp::io
