// dsp: the command-line program. Argument parsing and printing only; planning lives in
// dsp::core and file formats in dsp::io.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "dsp/dsp.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/path_writer.hpp"
#include "dsp/io/scenario.hpp"

namespace {

/// A bad argument or unreadable input: reported as one line on stderr, exit status 2.
struct UsageError {
  std::string message;
};

struct PlanOptions {
  std::string map;
  std::string start, goal, start_world, goal_world;
  std::string queries, scen;
  std::size_t every = 1;
  double free_cost = dsp::CostParams{}.free_cost;
  double unknown_cost = dsp::CostParams{}.unknown_cost;
  std::int32_t risk_radius = dsp::CostParams{}.risk_radius_cells;
  std::string risk_formula = "released";
  std::string output = "text";
  double max_time_s = 0.0;
};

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

dsp::Cell parse_cell(const std::string& text, const std::string& flag, bool three_d) {
  const std::vector<double> v = parse_numbers(text, flag);
  if (three_d && v.size() != 3)
    throw UsageError{flag + ": the map is 3D, give X,Y,Z"};
  for (const double x : v) {
    if (x != std::floor(x) || std::abs(x) > 2e9) {
      throw UsageError{flag + ": cell indices must be integers, got '" + text + "'"};
    }
  }
  return dsp::Cell{static_cast<std::int32_t>(v[0]), static_cast<std::int32_t>(v[1]),
                   v.size() == 3 ? static_cast<std::int32_t>(v[2]) : 0};
}

/// A world point to its cell; a point outside the map is a usage error naming the map's extent.
dsp::Cell parse_world(const std::string& text, const std::string& flag,
                      const dsp::GridGeometry& geo) {
  const std::vector<double> v = parse_numbers(text, flag);
  if (!geo.is_2d() && v.size() != 3)
    throw UsageError{flag + ": the map is 3D, give x,y,z"};
  const dsp::Point p{v[0], v[1], v.size() == 3 ? v[2] : geo.to_world(dsp::Cell{}).z};
  const std::optional<dsp::Cell> c = geo.to_cell(p);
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

dsp::RiskFormula parse_formula(const std::string& s) {
  if (s == "released")
    return dsp::RiskFormula::released;
  if (s == "paper")
    return dsp::RiskFormula::paper;
  throw UsageError{"--risk-formula: expected 'released' or 'paper', got '" + s + "'"};
}

std::string cell_text(const dsp::Cell& c, bool three_d) {
  std::ostringstream os;
  os << '(' << c.x << ',' << c.y;
  if (three_d)
    os << ',' << c.z;
  os << ')';
  return os.str();
}

int run_plan(const PlanOptions& o) {
  const int sources =
      !o.queries.empty() + !o.scen.empty() +
      (!o.start.empty() || !o.start_world.empty() || !o.goal.empty() || !o.goal_world.empty());
  if (sources == 0) {
    throw UsageError{
        "give --start and --goal (or --start-world/--goal-world), --queries or --scen"};
  }
  if (sources > 1) {
    throw UsageError{"--start/--goal, --queries and --scen are alternatives: give one of them"};
  }
  if (!o.start.empty() && !o.start_world.empty()) {
    throw UsageError{"give --start or --start-world, not both"};
  }
  if (!o.goal.empty() && !o.goal_world.empty()) {
    throw UsageError{"give --goal or --goal-world, not both"};
  }
  if (o.every == 0)
    throw UsageError{"--every: must be at least 1"};
  if (o.output != "text" && o.output != "json") {
    throw UsageError{"--output: expected 'text' or 'json', got '" + o.output + "'"};
  }
  dsp::CostParams params;
  params.free_cost = o.free_cost;
  params.unknown_cost = o.unknown_cost;
  params.risk_radius_cells = o.risk_radius;
  params.risk_formula = parse_formula(o.risk_formula);
  if (params.validate() != dsp::Status::ok) {
    std::ostringstream os;
    os << "invalid cost parameters: need 0 < --free-cost <= --unknown-cost (finite) and "
       << "0 <= --risk-radius <= " << dsp::CostParams::kMaxRiskRadius << "; got free "
       << o.free_cost << ", unknown " << o.unknown_cost << ", radius " << o.risk_radius;
    throw UsageError{os.str()};
  }

  dsp::io::Result<dsp::OccupancyGrid> map = dsp::io::read_map(o.map);
  if (!map)
    throw UsageError{map.error()};
  const dsp::GridGeometry geo = map.value().geometry();
  const bool three_d = !geo.is_2d();

  std::vector<dsp::io::Query> queries;
  if (!o.queries.empty() || !o.scen.empty()) {
    auto read = o.scen.empty() ? dsp::io::read_queries(o.queries) : dsp::io::read_scenario(o.scen);
    if (!read)
      throw UsageError{read.error()};
    std::vector<dsp::io::Query>& all = read.value();
    for (std::size_t i = 0; i < all.size(); i += o.every)
      queries.push_back(all[i]);
    const std::string& file = o.scen.empty() ? o.queries : o.scen;
    if (!all.empty() && all.front().three_d != three_d) {
      throw UsageError{file + ": " + (three_d ? "2D" : "3D") + " queries on the " +
                       (three_d ? "3D" : "2D") + " map " + o.map};
    }
  } else {
    if (o.start.empty() && o.start_world.empty())
      throw UsageError{"--start is missing"};
    if (o.goal.empty() && o.goal_world.empty())
      throw UsageError{"--goal is missing"};
    dsp::io::Query q;
    q.start = o.start.empty() ? parse_world(o.start_world, "--start-world", geo)
                              : parse_cell(o.start, "--start", three_d);
    q.goal = o.goal.empty() ? parse_world(o.goal_world, "--goal-world", geo)
                            : parse_cell(o.goal, "--goal", three_d);
    // One query given on the command line: a cell outside the map is a bad argument (in a
    // batch it is a result, start_out_of_map / goal_out_of_map, like any other).
    for (const auto& [cell, flag] : {std::pair{q.start, "--start"}, std::pair{q.goal, "--goal"}}) {
      if (!geo.contains(cell)) {
        std::ostringstream os;
        os << flag << ": cell " << cell_text(cell, three_d || cell.z != 0)
           << " is outside the map, which has " << geo.size_x << " x " << geo.size_y;
        if (three_d)
          os << " x " << geo.size_z;
        os << " cells";
        throw UsageError{os.str()};
      }
    }
    queries.push_back(q);
  }

  dsp::Planner planner;
  try {
    if (planner.set_map(std::move(map.value()), params) != dsp::Status::ok) {
      throw UsageError{o.map + ": the planner refused the map"};
    }
  } catch (const std::bad_alloc&) {
    std::ostringstream os;
    os << o.map << ": not enough memory to plan on " << geo.cell_count()
       << " cells (the planner keeps about 29 bytes per cell)";
    throw UsageError{os.str()};
  }

  const bool json = o.output == "json";
  std::size_t ok = 0, failed = 0, mismatched = 0;
  double total_time = 0.0;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const dsp::io::Query& q = queries[i];
    dsp::StopCondition stop;
    if (o.max_time_s > 0.0) {
      const auto deadline =
          std::chrono::steady_clock::now() + std::chrono::duration<double>(o.max_time_s);
      stop = [deadline] { return std::chrono::steady_clock::now() > deadline; };
    }
    const dsp::PlanResult r = planner.plan(q.start, q.goal, stop);
    total_time += r.stats.elapsed_s;
    r.ok() ? ++ok : ++failed;
    if (json) {
      dsp::io::QueryInfo info{i, q.start, q.goal, three_d, q.optimal_length};
      std::cout << dsp::io::to_json_line(r, info) << '\n';
      continue;
    }
    std::printf("%s -> %s: %s", cell_text(q.start, three_d).c_str(),
                cell_text(q.goal, three_d).c_str(), std::string(to_string(r.status)).c_str());
    if (r.ok()) {
      std::printf(", cost %.6f, length %.6f cells (%.3f m), %zu cells", r.cost, r.length_cells,
                  r.length_m, r.cells.size());
    }
    if (q.optimal_length) {
      const bool match = r.ok() && std::abs(r.length_cells - *q.optimal_length) <=
                                       1e-3 * std::max(1.0, std::abs(*q.optimal_length));
      if (!match)
        ++mismatched;
      std::printf(", published optimum %.6f%s", *q.optimal_length, match ? "" : " (differs)");
    }
    std::printf(", %llu expansions, %.3f ms\n", static_cast<unsigned long long>(r.stats.expansions),
                r.stats.elapsed_s * 1e3);
  }
  if (!json && queries.size() > 1) {
    std::printf("%zu queries: %zu with a path, %zu without", queries.size(), ok, failed);
    if (queries.front().optimal_length) {
      std::printf(", %zu differ from the published optimum", mismatched);
    }
    std::printf("; planning time %.3f s\n", total_time);
  }
  std::fflush(stdout);
  return 0;
}

int run_info(const std::string& path) {
  dsp::io::Result<dsp::OccupancyGrid> map = dsp::io::read_map(path);
  if (!map)
    throw UsageError{map.error()};
  const dsp::OccupancyGrid& grid = map.value();
  const dsp::GridGeometry& g = grid.geometry();
  std::printf("%s: %s grid %d x %d x %d cells, resolution %g m, origin (%g, %g, %g) m\n",
              path.c_str(), g.is_2d() ? "2D" : "3D", g.size_x, g.size_y, g.size_z, g.resolution_m,
              g.origin_m.x, g.origin_m.y, g.origin_m.z);
  std::printf("cells: %zu free, %zu unknown, %zu occupied\n", grid.count(dsp::CellState::free),
              grid.count(dsp::CellState::unknown), grid.count(dsp::CellState::occupied));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dsp: the D*+ risk-aware path planner (D* Lite on 2D and 3D occupancy maps)"};
  app.set_version_flag("--version", std::string("dsp ") + DSP_VERSION);
  app.require_subcommand(1);

  PlanOptions o;
  CLI::App* plan = app.add_subcommand("plan", "Plan minimum-cost paths on a map");
  plan->add_option("--map", o.map,
                   "Map file: .map, .3dmap (Moving AI), .yaml (ROS map_server), .bt/.ot (OctoMap)")
      ->required();
  plan->add_option("--start", o.start, "Start cell X,Y or X,Y,Z");
  plan->add_option("--goal", o.goal, "Goal cell X,Y or X,Y,Z");
  plan->add_option("--start-world", o.start_world, "Start position x,y[,z] in metres");
  plan->add_option("--goal-world", o.goal_world, "Goal position x,y[,z] in metres");
  plan->add_option("--queries", o.queries,
                   "File of queries: lines 'sx sy gx gy' or 'sx sy sz gx gy gz'");
  plan->add_option("--scen", o.scen, "Moving AI scenario file (.scen or .3dscen)");
  plan->add_option("--every", o.every, "Run every K-th query of --queries/--scen (first included)")
      ->capture_default_str();
  plan->add_option("--free-cost", o.free_cost, "Cost C_f of a free cell")->capture_default_str();
  plan->add_option("--unknown-cost", o.unknown_cost, "Cost C_u of an unknown cell")
      ->capture_default_str();
  plan->add_option("--risk-radius", o.risk_radius, "Risk radius r in cells (0 turns risk off)")
      ->capture_default_str();
  plan->add_option("--risk-formula", o.risk_formula,
                   "released: C_u/(d^2+2) within the (2r+1) box; paper: C_u/(d+1) where d < r")
      ->capture_default_str();
  plan->add_option("--output", o.output, "text (a short summary) or json (one object per line)")
      ->capture_default_str();
  plan->add_option("--max-time", o.max_time_s,
                   "Stop a query after this many seconds (status 'interrupted'); 0: no limit")
      ->capture_default_str();

  std::string info_map;
  CLI::App* info = app.add_subcommand("info", "Print a map's size, resolution and cell counts");
  info->add_option("--map", info_map, "Map file")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0)
      return app.exit(e);  // --help, --version
    std::cerr << "dsp: " << e.what() << " (run 'dsp --help' or 'dsp plan --help')\n";
    return 2;
  }
  try {
    if (plan->parsed())
      return run_plan(o);
    if (info->parsed())
      return run_info(info_map);
  } catch (const UsageError& e) {
    std::cerr << "dsp: " << e.message << '\n';
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "dsp: out of memory\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "dsp: internal error: " << e.what() << '\n';
    return 3;
  }
  return 0;
}
