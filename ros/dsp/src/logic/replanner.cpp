#include "dsp_node/replanner.hpp"

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace dsp::node {

std::string to_string(const Point& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", p.x, p.y, p.z);
  return buf;
}

static_assert(CostParams::kMaxRiskRadius == 64, "params.cpp's kMaxRisk");

CostParams cost_params(const NodeParams& params) {
  CostParams p;
  p.free_cost = params.free_cost;
  p.unknown_cost = params.unknown_value;
  p.risk_radius_cells = params.risk;
  p.risk_formula = params.risk_formula == "paper" ? RiskFormula::paper : RiskFormula::released;
  p.robot_radius_m = params.robot_radius;
  return p;
}

namespace {

std::string bounds_string(const GridGeometry& g) {
  const Point lo = g.origin_m;
  const Point hi{lo.x + g.size_x * g.resolution_m, lo.y + g.size_y * g.resolution_m,
                 lo.z + g.size_z * g.resolution_m};
  return to_string(lo) + " to " + to_string(hi);
}

std::string megabytes(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MB", static_cast<double>(bytes) / 1e6);
  return buf;
}

void append(std::string& out, const std::string& line) {
  if (line.empty()) {
    return;
  }
  if (!out.empty()) {
    out += "; ";
  }
  out += line;
}

}  // namespace

Replanner::Replanner(const NodeParams& params) : params_(params) {
  planner_.set_crossing_bound(params_.crossing_bound);
  if (params_.max_memory_mb > 0.0) {
    planner_.set_search_memory_limit(static_cast<std::size_t>(params_.max_memory_mb * 1e6));
  }
}

std::optional<Cell> Replanner::cell_of(const Point& p) const {
  if (!planner_.has_map()) {
    return std::nullopt;
  }
  const GridGeometry& g = planner_.grid().geometry();
  Point q = p;
  if (g.is_2d()) {
    q.z = g.origin_m.z + 0.5 * g.resolution_m;
  }
  return g.to_cell(q);
}

Outcome Replanner::on_map(OccupancyGrid grid) {
  // Unbounded maps: a goal (or start) past the map's edge stays in the map as unknown space, so
  // that a new map does not drop it and the next grow it back.
  std::vector<Point> keep;
  for (const std::optional<Point>& p : {goal_, start_}) {
    if (p) {
      keep.push_back(*p);
    }
  }
  if (!keep.empty() && grid.geometry().valid()) {
    const std::optional<GridGeometry> bigger = grown_geometry(grid.geometry(), keep);
    if (bigger && !(*bigger == grid.geometry())) {
      grid = grid.grown(*bigger);
    }
  }
  const GridGeometry geometry = grid.geometry();
  if (params_.max_memory_mb > 0.0) {
    const std::uint64_t need = Planner::memory_estimate(grid, cost_params(params_));
    if (static_cast<double>(need) > params_.max_memory_mb * 1e6) {
      return {false, "map of " + size_string(geometry) + " cells ignored: the planner would need " +
                         megabytes(need) + ", max_memory_mb is " +
                         std::to_string(params_.max_memory_mb)};
    }
  }
  std::string message;
  if (planner_.has_map()) {
    const double old_resolution = planner_.grid().geometry().resolution_m;
    // Checked here first (Planner::update_map's map_mismatch rule) so that the new grid can be
    // moved into update_map (a copy would cost a grid's bytes, 33 MB on freiburg1_360) and still
    // go to set_map when it does not fit.
    if (cell_offset(planner_.grid().geometry(), geometry))
      return applied(planner_.update_map(std::move(grid)), geometry, message);
    message = "map resolution " + std::to_string(geometry.resolution_m) + " m differs from " +
              std::to_string(old_resolution) +
              " m (or its cells are not aligned with the last map's): rebuilt the planner, "
              "the search starts afresh";
    ++rebuilds_;
  }
  return applied(planner_.set_map(std::move(grid), cost_params(params_)), geometry, message);
}

Outcome Replanner::applied(Status s, const GridGeometry& geometry, std::string& message) {
  if (s == Status::invalid_parameters && cost_params(params_).validate(geometry) != Status::ok) {
    return {false, "map of " + size_string(geometry) + " cells ignored: robot_radius " +
                       std::to_string(params_.robot_radius) + " m is more than " +
                       std::to_string(CostParams::kMaxRobotRadiusCells) +
                       " cells of its resolution " + std::to_string(geometry.resolution_m) + " m"};
  }
  if (s != Status::ok)
    return {false, "map of " + size_string(geometry) +
                       " cells ignored: " + std::string(dsp::to_string(s))};
  ++maps_applied_;
  reapply(message);
  return {true, message};
}

void Replanner::reapply(std::string& message) {
  if (goal_ && !planner_.goal()) {
    const Outcome o = apply_goal(*goal_);
    if (!o.accepted) {
      append(message, o.message);
    }
  }
  if (start_ && !planner_.start()) {
    const Outcome o = apply_start(*start_);
    if (!o.accepted) {
      append(message, o.message);
    }
  }
}

Outcome Replanner::grow_to(const Point& p, const std::string& name) {
  const GridGeometry before = planner_.grid().geometry();
  const Point points[1] = {p};
  const std::optional<GridGeometry> bigger = grown_geometry(before, points);
  const std::string where =
      name + " " + to_string(p) + " is outside the map (" + bounds_string(before) + ")";
  if (!bigger) {
    return {false, where +
                       " and too far from it to grow the map to it (a grid holds fewer than "
                       "2^40 cells, at most 2^23 along each axis)"};
  }
  if (params_.max_memory_mb > 0.0) {
    const std::uint64_t need = Planner::memory_estimate(*bigger) + planner_.grid().memory_bytes() +
                               planner_.memory_bytes();
    if (static_cast<double>(need) > params_.max_memory_mb * 1e6) {
      return {false, where + ": growing the map to it would need about " + megabytes(need) +
                         ", max_memory_mb is " + std::to_string(params_.max_memory_mb)};
    }
  }
  const Status s = planner_.grow_to_include(points);
  if (s != Status::ok) {
    return {false, where + ": growing the map failed: " + std::string(dsp::to_string(s))};
  }
  return {true, name + " " + to_string(p) + " lies outside the map: grown with unknown cells to " +
                    size_string(*bigger) + " cells (" + bounds_string(*bigger) + ")"};
}

Outcome Replanner::apply_goal(const Point& p) {
  std::optional<Cell> c = cell_of(p);
  std::string grown;
  if (!c) {
    Outcome o = grow_to(p, "goal");
    if (!o.accepted) {
      return o;
    }
    grown = std::move(o.message);
    c = cell_of(p);
  }
  const GridGeometry& g = planner_.grid().geometry();
  if (planner_.grid().at(*c) == CellState::occupied) {
    return {false,
            "goal " + to_string(p) + " is in an occupied cell " + dsp::to_string(*c, !g.is_2d())};
  }
  if (planner_.goal() && *planner_.goal() == *c) {
    return {true, grown};  // the same cell: keep the search
  }
  const Status s = planner_.set_goal(*c);
  if (s != Status::ok) {
    return {false, "goal " + to_string(p) + " refused: " + std::string(dsp::to_string(s))};
  }
  return {true, grown};
}

Outcome Replanner::apply_start(const Point& p) {
  std::optional<Cell> c = cell_of(p);
  std::string grown;
  if (!c) {
    Outcome o = grow_to(p, "start");
    if (!o.accepted) {
      return o;
    }
    grown = std::move(o.message);
    c = cell_of(p);
  }
  if (planner_.start() && *planner_.start() == *c) {
    return {true, grown};
  }
  const Status s = planner_.set_start(*c);
  if (s != Status::ok) {
    return {false, "start " + to_string(p) + " refused: " + std::string(dsp::to_string(s))};
  }
  return {true, grown};
}

Outcome Replanner::on_goal(const Point& p) {
  if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) {
    return {false, "goal " + to_string(p) + " is not a finite point"};
  }
  if (!planner_.has_map()) {
    goal_ = p;
    return {true, "goal " + to_string(p) + " kept until the first map arrives"};
  }
  Outcome o = apply_goal(p);
  if (o.accepted) {
    goal_ = p;
  }
  return o;
}

Outcome Replanner::on_start(const Point& p) {
  if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) {
    return {false, "start " + to_string(p) + " is not a finite point"};
  }
  if (!planner_.has_map()) {
    start_ = p;
    return {};
  }
  Outcome o = apply_start(p);
  if (o.accepted) {
    start_ = p;
  }
  return o;
}

Replan Replanner::replan(const StopCondition& stop) {
  Replan out;
  if (!planner_.has_map()) {
    out.result.status = Status::no_map;
  } else if (!goal_) {
    out.result.status = Status::no_goal;  // the planner's goal may be a path_between() query's
  } else if (!start_) {
    out.result.status = Status::no_start;
  } else {
    out.result = planner_.plan(stop);
  }
  const Status s = out.result.status;
  if (s == Status::interrupted) {
    out.status = "interrupted by newer input";
    return out;
  }
  const bool has_path = s == Status::ok;
  if (has_path) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "ok: %zu cells, %.3f m, cost %.9g", out.result.cells.size(),
                  out.result.length_m, out.result.cost);
    out.status = buf;
  } else {
    out.status = "no path: " + std::string(dsp::to_string(s));
    if (s == Status::no_map) {
      out.status += " (waiting for " + params_.map_topic + ")";
    } else if (s == Status::no_goal) {
      out.status += " (publish a goal on dsp/set_goal)";
    } else if (s == Status::no_start) {
      out.status += params_.use_gazebo_odom ? " (waiting for " + params_.odom_topic + ")"
                                            : " (publish a start on dsp/set_start)";
    } else if (s == Status::start_in_clearance || s == Status::goal_in_clearance) {
      const bool is_start = s == Status::start_in_clearance;
      const std::optional<Cell> c = is_start ? planner_.start() : planner_.goal();
      if (c) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      " (the %s lies %.3g m from the nearest obstacle, within robot_radius %g m)",
                      is_start ? "start" : "goal",
                      obstacle_distance_m(planner_.grid(), *c, params_.robot_radius),
                      params_.robot_radius);
        out.status += buf;
      }
    }
  }
  out.changed =
      !replanned_ || has_path != last_had_path_ || (has_path && out.result.cells != last_cells_);
  replanned_ = true;
  last_had_path_ = has_path;
  if (has_path) {
    last_cells_ = out.result.cells;
  } else {
    last_cells_.clear();
  }
  return out;
}

PlanResult Replanner::path_between(const Point& start, const Point& stop) {
  PlanResult r;
  if (!planner_.has_map()) {
    r.status = Status::no_map;
    return r;
  }
  // Points past the map's edge grow it (unknown space), as a goal does; points too far for a
  // grid (invalid_parameters) leave it as it is and are reported as outside below.
  const Point both[2] = {start, stop};
  if (const Status grown = planner_.grow_to_include(both); grown == Status::out_of_memory) {
    r.status = grown;  // the planner holds no map now
    return r;
  }
  const std::optional<Cell> a = cell_of(start);
  const std::optional<Cell> b = cell_of(stop);
  if (!a) {
    r.status = Status::start_out_of_map;
    return r;
  }
  if (!b) {
    r.status = Status::goal_out_of_map;
    return r;
  }
  const std::optional<Cell> own_start = planner_.start();
  const std::optional<Cell> own_goal = planner_.goal();
  r = planner_.plan(*a, *b);
  if (own_start) {
    (void)planner_.set_start(*own_start);
  }
  if (own_goal && *own_goal != *b) {
    (void)planner_.set_goal(*own_goal);
  }
  return r;
}

}  // namespace dsp::node
