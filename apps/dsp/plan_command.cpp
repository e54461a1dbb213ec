// `dsp plan`: minimum-cost paths for one query or a batch of queries.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/path_writer.hpp"
#include "dsp/io/scenario.hpp"

namespace dsp::cli {
namespace {

struct PlanOptions {
  std::string map;
  std::string start, goal, start_world, goal_world;
  std::string queries, scen;
  std::size_t every = 1;
  CostOptions cost;
  std::string output = "text";
  double max_time_s = 0.0;
};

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
  const CostParams params = to_params(o.cost);

  dsp::io::Result<OccupancyGrid> map = dsp::io::read_map(o.map);
  if (!map)
    throw UsageError{map.error()};
  const GridGeometry geo = map.value().geometry();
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
    require_inside(q.start, "--start", geo);
    require_inside(q.goal, "--goal", geo);
    queries.push_back(q);
  }

  Planner planner;
  try {
    if (planner.set_map(std::move(map.value()), params) != Status::ok) {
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
    StopCondition stop;
    if (o.max_time_s > 0.0) {
      const auto deadline =
          std::chrono::steady_clock::now() + std::chrono::duration<double>(o.max_time_s);
      stop = [deadline] { return std::chrono::steady_clock::now() > deadline; };
    }
    const PlanResult r = planner.plan(q.start, q.goal, stop);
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

}  // namespace

Command add_plan_command(CLI::App& parent) {
  auto o = std::make_shared<PlanOptions>();
  CLI::App* plan = parent.add_subcommand("plan", "Plan minimum-cost paths on a map");
  plan->add_option("--map", o->map,
                   "Map file: .map, .3dmap (Moving AI), .yaml (ROS map_server), .bt/.ot (OctoMap)")
      ->required();
  plan->add_option("--start", o->start, "Start cell X,Y or X,Y,Z");
  plan->add_option("--goal", o->goal, "Goal cell X,Y or X,Y,Z");
  plan->add_option("--start-world", o->start_world, "Start position x,y[,z] in metres");
  plan->add_option("--goal-world", o->goal_world, "Goal position x,y[,z] in metres");
  plan->add_option("--queries", o->queries,
                   "File of queries: lines 'sx sy gx gy' or 'sx sy sz gx gy gz'");
  plan->add_option("--scen", o->scen, "Moving AI scenario file (.scen or .3dscen)");
  plan->add_option("--every", o->every, "Run every K-th query of --queries/--scen (first included)")
      ->capture_default_str();
  add_cost_options(*plan, o->cost);
  plan->add_option("--output", o->output, "text (a short summary) or json (one object per line)")
      ->capture_default_str();
  plan->add_option("--max-time", o->max_time_s,
                   "Stop a query after this many seconds (status 'interrupted'); 0: no limit")
      ->capture_default_str();
  return Command{plan, [o] { return run_plan(*o); }};
}

}  // namespace dsp::cli
