// Writers of planning results.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "dsp/geometry.hpp"
#include "dsp/planner.hpp"
#include "dsp/smooth.hpp"

namespace dsp::io {

/// What a result line says about the query it answers.
struct QueryInfo {
  std::size_t index = 0;  ///< 0-based position in the input
  Cell start;
  Cell goal;
  bool three_d = false;                  ///< write cells and points with z
  std::optional<double> optimal_length;  ///< published optimum, when the input had one
  std::optional<std::size_t> stage;      ///< with updates: 0 for the initial map, k after batch k
  std::optional<double> update_time_s;   ///< with updates: time to apply the stage's batch
  /// With `dsp plan --smooth`: the smoothing of the path (not owned; null: no "smoothed" key).
  const SmoothResult* smoothed = nullptr;
};

/// One JSON object on one line (no trailing newline):
/// {"query", "start", "goal", "status", "cost", "length", "length_m", "cells", "points",
///  "expansions", "safety_restarts", "fresh_wins", "time_s"[, "optimal"][, "stage"][,
///  "update_time_s"]}. `fresh_wins` counts replans a fresh search raced against the repair won
/// (SearchStats).
/// `safety_restarts` counts repairs abandoned for a fresh search (SearchStats; 0 unless the
/// planner's safety net caught a runaway repair). `time_s` is the plan's
/// (or replan's) search time; `update_time_s` the time the stage's map change took. `cost`,
/// `length` and `length_m` are null unless the status is "ok"; `cells` are [x,y] or [x,y,z], start
/// first; `points` are world metres. Numbers are written with enough digits to round-trip a double.
/// With query.smoothed set, a last key "smoothed": {"kind": "polyline"|"curve", "points":
/// [[x,y(,z)], ...] (world metres), "cells_xyz": [[x,y(,z)], ...] (the same vertices in continuous
/// cell units: cell (x,y,z) spans [x,x+1) x [y,y+1) x [z,z+1)), "cost" (line integral, units of
/// "cost"), "length_m"}, or null when the plan or the smoothing failed.
[[nodiscard]] std::string to_json_line(const PlanResult& result, const QueryInfo& query);

}  // namespace dsp::io
