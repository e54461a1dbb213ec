// Batch query readers: plain query lists and Moving AI scenario files.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "dsp/geometry.hpp"
#include "dsp/io/result.hpp"

namespace dsp::io {

struct Query {
  Cell start;
  Cell goal;
  std::optional<double> optimal_length;  ///< published optimum (scenario files only)
  bool three_d = false;                  ///< the input gave 3D cells (6 values, or a .3dscen)
};

/// Lines `sx sy gx gy` (2D) or `sx sy sz gx gy gz` (3D), cells; blank lines and lines starting
/// with '#' are skipped. All lines must have the same arity.
[[nodiscard]] Result<std::vector<Query>> read_queries(const std::string& path);

/// Moving AI `.scen` (`version 1`, then `bucket map width height sx sy gx gy optimal`, tab or
/// space separated).
[[nodiscard]] Result<std::vector<Query>> read_movingai_scen(const std::string& path);

/// Warframe `.3dscen` (`version 1`, the map's name, then `sx sy sz gx gy gz optimal ratio`).
[[nodiscard]] Result<std::vector<Query>> read_movingai_3dscen(const std::string& path);

/// Chooses by extension: .scen or .3dscen.
[[nodiscard]] Result<std::vector<Query>> read_scenario(const std::string& path);

}  // namespace dsp::io
