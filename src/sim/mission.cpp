// The simulated mission loop (see mission.hpp) and the clearance distance transform.
#include "dsp/sim/mission.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "dsp/sim/sensor.hpp"

namespace dsp::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// One line of the squared distance transform: d[q] = min_p (q - p)^2 + f[p] over the sites p
/// with a finite f[p] (the lower envelope of parabolas). v, z: scratch of sizes n and n + 1.
void distance_transform_1d(const double* f, double* d, std::int32_t* v, double* z, std::int32_t n) {
  std::int32_t k = -1;  // index of the rightmost parabola of the envelope
  for (std::int32_t q = 0; q < n; ++q) {
    if (f[q] == kInf)
      continue;
    const double fq = f[q] + static_cast<double>(q) * q;
    double s = -kInf;
    while (k >= 0) {
      const std::int32_t p = v[k];
      s = (fq - (f[p] + static_cast<double>(p) * p)) / (2.0 * (q - p));
      if (s > z[k])
        break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -kInf : s;
    z[k + 1] = kInf;
  }
  if (k < 0) {
    std::fill(d, d + n, kInf);
    return;
  }
  std::int32_t j = 0;
  for (std::int32_t q = 0; q < n; ++q) {
    while (z[j + 1] < q)
      ++j;
    const double dq = q - v[j];
    d[q] = dq * dq + f[v[j]];
  }
}

double median(std::vector<double> v) {
  if (v.empty())
    return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (v.size() % 2 == 1)
    return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

double step_length(const Cell& a, const Cell& b) {
  const int axes = (a.x != b.x) + (a.y != b.y) + (a.z != b.z);
  return std::sqrt(static_cast<double>(axes));
}

/// The inputs' problems as a message, or an empty string.
std::string check_inputs(const OccupancyGrid& truth, const std::optional<OccupancyGrid>& prior,
                         const MissionOptions& o, const CostParams& params) {
  const GridGeometry& geo = truth.geometry();
  if (!geo.valid() || truth.size() != geo.cell_count())
    return "the truth grid has an invalid geometry";
  const bool three_d = !geo.is_2d();
  if (prior && !(prior->geometry() == geo && prior->size() == truth.size())) {
    const GridGeometry& pg = prior->geometry();
    std::ostringstream os;
    os << "the prior map has " << size_string(pg) << " cells (resolution " << pg.resolution_m
       << " m, origin " << pg.origin_m.x << "," << pg.origin_m.y << "," << pg.origin_m.z
       << "), the truth " << size_string(geo) << " (resolution " << geo.resolution_m
       << " m, origin " << geo.origin_m.x << "," << geo.origin_m.y << "," << geo.origin_m.z
       << "): they must have the same geometry";
    return os.str();
  }
  if (!geo.contains(o.start)) {
    return "the start " + to_string(o.start, three_d || o.start.z != 0) +
           " is outside the map, which has " + size_string(geo) + " cells";
  }
  if (!geo.contains(o.goal)) {
    return "the goal " + to_string(o.goal, three_d || o.goal.z != 0) +
           " is outside the map, which has " + size_string(geo) + " cells";
  }
  const CellState s = truth.at(o.start);
  if (s != CellState::free) {
    return "the start " + to_string(o.start, three_d) + " is " +
           (s == CellState::occupied ? "occupied" : "unknown") + " in the truth";
  }
  if (!(o.sensor_range_cells > 0.0) || !std::isfinite(o.sensor_range_cells))
    return "the sensor range must be a positive number of cells";
  if (o.max_steps < 0)
    return "max_steps must not be negative";
  if (params.validate() != Status::ok)
    return "invalid cost parameters";
  if (params.validate(geo) != Status::ok)
    return "the robot radius is more than " + std::to_string(CostParams::kMaxRobotRadiusCells) +
           " cells of the map";
  return {};
}

}  // namespace

std::string_view to_string(Baseline b) {
  switch (b) {
    case Baseline::dsp:
      return "dsp";
    case Baseline::dstar_lite:
      return "dstar-lite";
    case Baseline::no_risk:
      return "no-risk";
    case Baseline::no_unknown:
      return "no-unknown";
  }
  return "?";
}

std::optional<Baseline> parse_baseline(std::string_view text) {
  std::string s(text);
  std::replace(s.begin(), s.end(), '_', '-');
  for (const Baseline b :
       {Baseline::dsp, Baseline::dstar_lite, Baseline::no_risk, Baseline::no_unknown}) {
    if (s == to_string(b))
      return b;
  }
  return std::nullopt;
}

CostParams apply_baseline(CostParams params, Baseline b) {
  if (b == Baseline::dstar_lite || b == Baseline::no_unknown)
    params.unknown_cost = params.free_cost;
  if (b == Baseline::dstar_lite || b == Baseline::no_risk)
    params.risk_radius_cells = 0;
  return params;
}

std::string_view to_string(MissionStatus s) {
  switch (s) {
    case MissionStatus::reached:
      return "reached";
    case MissionStatus::no_path:
      return "no_path";
    case MissionStatus::step_limit:
      return "step_limit";
    case MissionStatus::invalid_input:
      return "invalid_input";
  }
  return "?";
}

std::vector<float> clearance_sq(const OccupancyGrid& grid) {
  const GridGeometry& geo = grid.geometry();
  const std::size_t n = grid.size();
  std::vector<float> out(n);
  bool any = false;
  const std::vector<CellState> cells = grid.dense();
  for (std::size_t i = 0; i < n; ++i) {
    const bool occupied = cells[i] == CellState::occupied;
    out[i] = occupied ? 0.0f : std::numeric_limits<float>::infinity();
    any = any || occupied;
  }
  if (!any)
    return out;
  const std::int32_t sizes[3] = {geo.size_x, geo.size_y, geo.size_z};
  const std::size_t strides[3] = {1, static_cast<std::size_t>(geo.size_x),
                                  static_cast<std::size_t>(geo.size_x) * geo.size_y};
  const std::int32_t longest = std::max({sizes[0], sizes[1], sizes[2]});
  std::vector<double> f(static_cast<std::size_t>(longest));
  std::vector<double> d(static_cast<std::size_t>(longest));
  std::vector<std::int32_t> v(static_cast<std::size_t>(longest));
  std::vector<double> z(static_cast<std::size_t>(longest) + 1);
  for (int axis = 0; axis < 3; ++axis) {
    const std::int32_t len = sizes[axis];
    if (len == 1)
      continue;
    const std::size_t stride = strides[axis];
    for (std::size_t first = 0; first < n; ++first) {
      // `first` starts a line along `axis` when its coordinate on that axis is 0.
      if ((first / stride) % static_cast<std::size_t>(len) != 0)
        continue;
      for (std::int32_t q = 0; q < len; ++q)
        f[q] = static_cast<double>(out[first + q * stride]);
      distance_transform_1d(f.data(), d.data(), v.data(), z.data(), len);
      for (std::int32_t q = 0; q < len; ++q)
        out[first + q * stride] = static_cast<float>(d[q]);
    }
  }
  return out;
}

MissionResult run_mission(const OccupancyGrid& truth, const std::optional<OccupancyGrid>& prior,
                          const MissionOptions& options, const StepCallback& on_step) {
  MissionResult res;
  res.baseline = options.baseline;
  res.params = apply_baseline(options.cost, options.baseline);
  res.message = check_inputs(truth, prior, options, res.params);
  if (!res.message.empty()) {
    res.status = MissionStatus::invalid_input;
    return res;
  }
  const GridGeometry& geo = truth.geometry();
  const std::int64_t max_steps =
      options.max_steps > 0
          ? options.max_steps
          : 20 * (static_cast<std::int64_t>(geo.size_x) + geo.size_y + geo.size_z);

  OccupancyGrid map = prior ? *prior : OccupancyGrid(geo, CellState::unknown);
  Planner planner;
  if (planner.set_map(map, res.params) != Status::ok ||
      planner.set_goal(options.goal) != Status::ok) {
    res.status = MissionStatus::invalid_input;
    res.message = "the planner refused the map or the goal";
    return res;
  }

  // The robot's body in cells (the planner's definition, robot_radius_d2).
  const std::int32_t body_d2 = robot_radius_d2(res.params.robot_radius_m, geo);
  std::int32_t body_reach = 0;
  while ((body_reach + 1) * (body_reach + 1) <= body_d2)
    ++body_reach;
  const std::int32_t body_z = geo.is_2d() ? 0 : body_reach;

  Cell robot = options.start;
  res.trajectory.push_back(robot);
  std::vector<CellUpdate> changes;
  std::size_t pending_changes = 0;   // bumper changes since the last replan
  std::vector<CellUpdate> reported;  // what the step callback is told changed
  std::int64_t attempts = 0;
  while (true) {
    if (robot == options.goal) {
      res.status = MissionStatus::reached;
      break;
    }
    if (attempts >= max_steps) {
      res.status = MissionStatus::step_limit;
      break;
    }
    if (on_step)
      reported.assign(changes.begin(),
                      changes.begin() + static_cast<std::ptrdiff_t>(pending_changes));
    changes.clear();
    sense(truth, map, robot, options.sensor_range_cells, changes);
    planner.update_cells(changes);  // cells are inside the grid: cannot fail
    planner.set_start(robot);
    const PlanResult plan = planner.plan();
    ++res.replans;
    res.replan_times_s.push_back(plan.stats.elapsed_s);
    res.expansions += plan.stats.expansions;
    res.last_plan_status = plan.status;

    std::size_t through = 0;
    for (const Cell& c : plan.cells)
      through += truth.at(c) == CellState::occupied;
    if (through > 0) {
      ++res.plans_through_obstacles;
      res.max_obstacle_cells_on_plan = std::max(res.max_obstacle_cells_on_plan, through);
    }
    if (on_step) {
      StepRecord rec;
      rec.step = res.replans - 1;
      rec.position = robot;
      rec.changed = changes.size() + pending_changes;
      reported.insert(reported.end(), changes.begin(), changes.end());
      rec.changes = reported;
      rec.plan_status = plan.status;
      rec.replan_time_s = plan.stats.elapsed_s;
      rec.expansions = plan.stats.expansions;
      rec.path_cost = plan.ok() ? plan.cost : 0.0;
      rec.path = plan.cells;
      rec.obstacle_cells_on_path = through;
      rec.map = &map;
      on_step(rec);
    }
    pending_changes = 0;
    if (!plan.ok() || plan.cells.size() < 2) {
      res.status = MissionStatus::no_path;
      break;
    }
    if (res.first_path.empty() && res.replans == 1)
      res.first_path = plan.cells;
    res.last_path = plan.cells;
    res.last_path_cost = plan.cost;

    // Attempt the move: every cell of its box but the robot's own must be free in the truth.
    ++attempts;
    const Cell next = plan.cells[1];
    bool blocked = false;
    changes.clear();
    for (const std::int32_t x : {robot.x, next.x}) {
      for (const std::int32_t y : {robot.y, next.y}) {
        for (const std::int32_t z : {robot.z, next.z}) {
          const Cell c{x, y, z};
          if (c == robot || truth.at(c) == CellState::free)
            continue;
          blocked = true;
          if (map.at(c) != CellState::occupied) {  // the bumper feels it
            map.set(c, CellState::occupied);
            changes.push_back(CellUpdate{c, CellState::occupied});
          }
        }
      }
    }
    // The robot's body (CostParams::robot_radius_m): an occupied truth cell within the radius
    // of the cell it moves to is a collision too, felt and marked like the box's.
    if (!blocked && body_d2 > 0) {
      for (std::int32_t dz = -body_z; dz <= body_z; ++dz) {
        for (std::int32_t dy = -body_reach; dy <= body_reach; ++dy) {
          for (std::int32_t dx = -body_reach; dx <= body_reach; ++dx) {
            const Cell c{next.x + dx, next.y + dy, next.z + dz};
            if (dx * dx + dy * dy + dz * dz > body_d2 || !geo.contains(c) ||
                truth.at(c) != CellState::occupied)
              continue;
            blocked = true;
            if (map.at(c) != CellState::occupied) {
              map.set(c, CellState::occupied);
              changes.push_back(CellUpdate{c, CellState::occupied});
            }
          }
        }
      }
    }
    if (blocked) {
      ++res.collisions;
      planner.update_cells(changes);
      pending_changes = changes.size();
      continue;
    }
    res.travelled += step_length(robot, next);
    ++res.steps;
    robot = next;
    res.trajectory.push_back(robot);
  }

  const std::vector<float> clearance = clearance_sq(truth);
  float best = std::numeric_limits<float>::infinity();
  for (const Cell& c : res.trajectory)
    best = std::min(best, clearance[geo.index(c)]);
  res.min_clearance = std::sqrt(static_cast<double>(best));
  res.replan_time_median_s = median(res.replan_times_s);
  res.replan_time_max_s = res.replan_times_s.empty() ? 0.0
                                                     : *std::max_element(res.replan_times_s.begin(),
                                                                         res.replan_times_s.end());
  res.final_map = std::move(map);
  return res;
}

}  // namespace dsp::sim
