// Argument parsers and helpers shared by the subcommands.
#include "cli.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <new>
#include <optional>
#include <sstream>
#include <utility>

#include <unistd.h>

#include "dsp/io/map_reader.hpp"

namespace dsp::cli {

std::vector<double> parse_numbers(const std::string& text, const std::string& flag) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto first = item.find_first_not_of(" \t");
    const auto last = item.find_last_not_of(" \t");
    if (first == std::string::npos)
      throw UsageError{flag + ": empty coordinate in '" + text + "'"};
    item = item.substr(first, last - first + 1);
    double v = 0.0;
    const auto [p, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (ec != std::errc() || p != item.data() + item.size() || !std::isfinite(v)) {
      throw UsageError{flag + ": '" + item + "' is not a number"};
    }
    values.push_back(v);
  }
  if (values.size() != 2 && values.size() != 3) {
    throw UsageError{flag + ": expected X,Y or X,Y,Z, got '" + text + "'"};
  }
  return values;
}

Cell parse_cell(const std::string& text, const std::string& flag, bool three_d) {
  const std::vector<double> v = parse_numbers(text, flag);
  if (three_d && v.size() != 3)
    throw UsageError{flag + ": the map is 3D, give X,Y,Z"};
  for (const double x : v) {
    if (x != std::floor(x) || std::abs(x) > 2e9) {
      throw UsageError{flag + ": cell indices must be integers, got '" + text + "'"};
    }
  }
  return Cell{static_cast<std::int32_t>(v[0]), static_cast<std::int32_t>(v[1]),
              v.size() == 3 ? static_cast<std::int32_t>(v[2]) : 0};
}

/// A world point to its cell; a point outside the map is a usage error naming the map's extent.
Point parse_point(const std::string& text, const std::string& flag, const GridGeometry& geo) {
  const std::vector<double> v = parse_numbers(text, flag);
  if (!geo.is_2d() && v.size() != 3)
    throw UsageError{flag + ": the map is 3D, give x,y,z"};
  return Point{v[0], v[1], v.size() == 3 ? v[2] : geo.to_world(Cell{}).z};
}

Cell parse_world(const std::string& text, const std::string& flag, const GridGeometry& geo) {
  const Point p = parse_point(text, flag, geo);
  const std::optional<Cell> c = geo.to_cell(p);
  if (!c) {
    std::ostringstream os;
    const double r = geo.resolution_m;
    os << flag << ": (" << text << ") is outside the map, which spans x [" << geo.origin_m.x << ", "
       << geo.origin_m.x + geo.size_x * r << ") y [" << geo.origin_m.y << ", "
       << geo.origin_m.y + geo.size_y * r << ")";
    if (!geo.is_2d()) {
      os << " z [" << geo.origin_m.z << ", " << geo.origin_m.z + geo.size_z * r << ")";
    }
    throw UsageError{os.str()};
  }
  return *c;
}

RiskFormula parse_formula(const std::string& s) {
  if (s == "released")
    return RiskFormula::released;
  if (s == "paper")
    return RiskFormula::paper;
  throw UsageError{"--risk-formula: expected 'released' or 'paper', got '" + s + "'"};
}

std::string cell_text(const Cell& c, bool three_d) {
  return to_string(c, three_d);
}

void require_inside(const Cell& cell, const std::string& flag, const GridGeometry& geo) {
  if (geo.contains(cell))
    return;
  const bool three_d = !geo.is_2d();
  std::ostringstream os;
  os << flag << ": cell " << cell_text(cell, three_d || cell.z != 0)
     << " is outside the map, which has " << size_string(geo) << " cells";
  throw UsageError{os.str()};
}

void add_cost_options(CLI::App& app, CostOptions& o) {
  app.add_option("--free-cost", o.free_cost, "Cost C_f of a free cell")->capture_default_str();
  app.add_option("--unknown-cost", o.unknown_cost, "Cost C_u of an unknown cell")
      ->capture_default_str();
  app.add_option("--risk-radius", o.risk_radius, "Risk radius r in cells (0 turns risk off)")
      ->capture_default_str();
  app.add_option("--risk-formula", o.risk_formula,
                 "released: C_u/(d^2+2) within the (2r+1) box; paper: C_u/(d+1) where d < r")
      ->capture_default_str();
  app.add_option("--robot-radius", o.robot_radius_m,
                 "Robot radius M in metres: cells whose centre lies within M of an occupied "
                 "cell's are blocked (the risk is measured from them); 0: a point robot")
      ->capture_default_str();
}

void check_robot_radius(const CostParams& params, const GridGeometry& geo,
                        const std::string& path) {
  if (params.validate(geo) == Status::ok)
    return;
  std::ostringstream os;
  os << "--robot-radius: " << params.robot_radius_m << " m is more than "
     << CostParams::kMaxRobotRadiusCells << " cells of " << path << " (resolution "
     << geo.resolution_m << " m)";
  throw UsageError{os.str()};
}

std::string clearance_note(Status st, const OccupancyGrid& grid, const Cell& start,
                           const Cell& goal, const CostParams& params) {
  if (st != Status::start_in_clearance && st != Status::goal_in_clearance)
    return "";
  const bool is_start = st == Status::start_in_clearance;
  const Cell& c = is_start ? start : goal;
  const double d = obstacle_distance_m(grid, c, params.robot_radius_m);
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "the %s %s lies %.3g m from the nearest obstacle, within the robot radius %g m",
                is_start ? "start" : "goal", cell_text(c, !grid.geometry().is_2d()).c_str(), d,
                params.robot_radius_m);
  return buf;
}

namespace {

std::string megabytes(std::uint64_t bytes) {
  std::ostringstream os;
  os.precision(bytes < 10'000'000 ? 2 : 0);
  os << std::fixed << static_cast<double>(bytes) / 1e6 << " MB";
  return os.str();
}

std::uint64_t physical_memory() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0)
    return std::uint64_t{8} << 30;  // unknown: assume a modest 8 GiB
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page);
}

}  // namespace

void add_memory_option(CLI::App& app, MemoryOptions& o) {
  app.add_option("--max-memory", o.max_memory_mb,
                 "Refuse maps whose grid and planner would need more than this many MB (0: 80% "
                 "of this machine's physical memory)")
      ->capture_default_str();
}

std::uint64_t memory_limit(const MemoryOptions& o) {
  if (!(o.max_memory_mb >= 0.0) || !std::isfinite(o.max_memory_mb))
    throw UsageError{"--max-memory: expected a number of MB >= 0 (0: 80% of physical memory)"};
  if (o.max_memory_mb == 0.0)
    return physical_memory() / 10 * 8;
  return static_cast<std::uint64_t>(std::min(o.max_memory_mb * 1e6, 1.8e19));
}

OccupancyGrid load_map(const std::string& path, const MemoryOptions& memory) {
  io::ReadOptions options;
  options.max_grid_bytes = memory_limit(memory);
  io::Result<OccupancyGrid> map = io::read_map(path, options);
  if (!map)
    throw UsageError{map.error()};
  return std::move(map.value());
}

namespace {

/// Throws UsageError when `need` bytes for planning on `cells` cells exceed the memory limit.
void require_fits(const std::string& path, std::size_t cells, std::uint64_t need,
                  const MemoryOptions& memory) {
  const std::uint64_t limit = memory_limit(memory);
  if (need > limit) {
    throw UsageError{path + ": planning on " + std::to_string(cells) + " cells needs about " +
                     megabytes(need) + ", more than the memory limit of " + megabytes(limit) +
                     (memory.max_memory_mb > 0.0 ? " (--max-memory)"
                                                 : " (80% of physical memory; see --max-memory)")};
  }
}

}  // namespace

std::uint64_t require_memory(const std::string& path, const GridGeometry& geo,
                             std::uint64_t other_bytes, const MemoryOptions& memory) {
  const std::uint64_t need = Planner::memory_estimate(geo) + other_bytes;
  require_fits(path, geo.cell_count(), need, memory);
  return need;
}

void install_map(Planner& planner, OccupancyGrid map, const CostParams& params,
                 const std::string& path, const MemoryOptions& memory, std::uint64_t other_bytes) {
  const GridGeometry geo = map.geometry();
  check_robot_radius(params, geo, path);
  // What the planner holds for this map's blocks, not only its box.
  const std::uint64_t need = Planner::memory_estimate(map, params) + other_bytes;
  require_fits(path, geo.cell_count(), need, memory);
  const Status st = planner.set_map(std::move(map), params);
  if (st == Status::out_of_memory) {
    throw UsageError{path + ": not enough memory to plan on " + std::to_string(geo.cell_count()) +
                     " cells (about " + megabytes(need) + ")"};
  }
  if (st != Status::ok)
    throw UsageError{path + ": the planner refused the map"};
  // The rest of the budget bounds each search (its state grows with the cells it touches): a
  // query that would need more ends with status out_of_memory.
  const std::uint64_t limit = memory_limit(memory);
  planner.set_search_memory_limit(
      static_cast<std::size_t>(std::max<std::uint64_t>(1, limit - need)));
}

void check_endpoint_flags(const std::string& cell, const std::string& world,
                          const std::string& name, bool required) {
  if (!cell.empty() && !world.empty())
    throw UsageError{"give --" + name + " or --" + name + "-world, not both"};
  if (required && cell.empty() && world.empty())
    throw UsageError{"--" + name + " (or --" + name + "-world) is missing"};
}

Cell endpoint(const std::string& cell, const std::string& world, const std::string& name,
              const GridGeometry& geo) {
  const Cell c = cell.empty() ? parse_world(world, "--" + name + "-world", geo)
                              : parse_cell(cell, "--" + name, !geo.is_2d());
  require_inside(c, "--" + name, geo);
  return c;
}

CostParams to_params(const CostOptions& o) {
  CostParams params;
  params.free_cost = o.free_cost;
  params.unknown_cost = o.unknown_cost;
  params.risk_radius_cells = o.risk_radius;
  params.risk_formula = parse_formula(o.risk_formula);
  params.robot_radius_m = o.robot_radius_m;
  if (!std::isfinite(o.robot_radius_m) || o.robot_radius_m < 0.0) {
    std::ostringstream os;
    os << "--robot-radius: expected a finite number of metres >= 0, got " << o.robot_radius_m;
    throw UsageError{os.str()};
  }
  if (params.validate() != Status::ok) {
    std::ostringstream os;
    os << "invalid cost parameters: need 0 < --free-cost <= --unknown-cost (finite) and "
       << "0 <= --risk-radius <= " << CostParams::kMaxRiskRadius << "; got free " << o.free_cost
       << ", unknown " << o.unknown_cost << ", radius " << o.risk_radius;
    throw UsageError{os.str()};
  }
  return params;
}

std::optional<SmoothOptions> smooth_options(const std::string& kind, double spacing_m) {
  if (kind.empty()) {
    if (spacing_m != 0.0)
      throw UsageError{"--smooth-spacing needs --smooth curve"};
    return std::nullopt;
  }
  SmoothOptions s;
  if (kind == "polyline")
    s.kind = SmoothKind::polyline;
  else if (kind == "curve")
    s.kind = SmoothKind::curve;
  else
    throw UsageError{"--smooth: expected 'polyline' or 'curve', got '" + kind + "'"};
  if (spacing_m != 0.0 && s.kind != SmoothKind::curve)
    throw UsageError{"--smooth-spacing needs --smooth curve"};
  s.spacing_m = spacing_m;
  if (!s.valid())
    throw UsageError{"--smooth-spacing: expected a finite number of metres >= 0 (0: one cell)"};
  return s;
}

}  // namespace dsp::cli
