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
#include <utility>
#include <vector>

#include "cli.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/path_writer.hpp"
#include "dsp/io/scenario.hpp"
#include "dsp/io/updates.hpp"

namespace dsp::cli {
namespace {

struct PlanOptions {
  std::string map;
  std::string start, goal, start_world, goal_world;
  std::string queries, scen;
  std::size_t every = 1;
  CostOptions cost;
  MemoryOptions memory;
  std::string output = "text";
  double max_time_s = 0.0;
  std::string updates;
  bool from_scratch = false;
  bool crossing_bound = false;
  bool region_bound = false;
  bool parallel = false;
  std::string smooth;  ///< "", "polyline" or "curve"
  double smooth_spacing_m = 0.0;
};

/// Sums over the queries of one stage.
struct StageTotals {
  std::size_t ok = 0, failed = 0, mismatched = 0;
  double plan_s = 0.0, update_s = 0.0;
  void add(const PlanResult& r, double update_time_s, const std::optional<double>& optimum) {
    r.ok() ? ++ok : ++failed;
    if (optimum && !matches(r, *optimum))
      ++mismatched;
    plan_s += r.stats.elapsed_s;
    update_s += update_time_s;
  }
  static bool matches(const PlanResult& r, double optimum) {
    return r.ok() && std::abs(r.length_cells - optimum) <= 1e-3 * std::max(1.0, std::abs(optimum));
  }
};

/// One query's result as a JSON line or a line of text, newline included.
std::string format_result(const dsp::io::Query& q, std::size_t index, const PlanResult& r,
                          bool three_d, bool json, std::optional<std::size_t> stage,
                          double update_s, const SmoothResult* smoothed, const std::string& note) {
  if (json) {
    dsp::io::QueryInfo info;
    info.index = index;
    info.start = q.start;
    info.goal = q.goal;
    info.three_d = three_d;
    info.optimal_length = q.optimal_length;
    info.stage = stage;
    if (stage && *stage > 0)
      info.update_time_s = update_s;
    info.smoothed = smoothed;
    return dsp::io::to_json_line(r, info) + "\n";
  }
  std::ostringstream os;
  char buf[160];
  if (stage)
    os << "stage " << *stage << ": ";
  os << cell_text(q.start, three_d) << " -> " << cell_text(q.goal, three_d) << ": "
     << to_string(r.status);
  if (!note.empty())
    os << " (" << note << ")";
  if (r.ok()) {
    std::snprintf(buf, sizeof buf, ", cost %.6f, length %.6f cells (%.3f m), %zu cells", r.cost,
                  r.length_cells, r.length_m, r.cells.size());
    os << buf;
  }
  if (q.optimal_length) {
    std::snprintf(buf, sizeof buf, ", published optimum %.6f%s", *q.optimal_length,
                  StageTotals::matches(r, *q.optimal_length) ? "" : " (differs)");
    os << buf;
  }
  std::snprintf(buf, sizeof buf, ", %llu expansions, %.3f ms",
                static_cast<unsigned long long>(r.stats.expansions), r.stats.elapsed_s * 1e3);
  os << buf;
  if (r.stats.safety_restarts > 0)
    os << ", " << r.stats.safety_restarts << " safety-net restart(s) of a runaway repair";
  if (smoothed != nullptr && r.ok()) {
    if (smoothed->ok()) {
      std::snprintf(buf, sizeof buf,
                    "; smoothed %s: cost %.6f, length %.6f cells (%.3f m), %zu vertices "
                    "(grid: cost %.6f, length %.3f m)",
                    std::string(to_string(smoothed->kind)).c_str(), smoothed->cost,
                    smoothed->length_cells, smoothed->length_m, smoothed->vertices.size(), r.cost,
                    r.length_m);
      os << buf;
      if (smoothed->kind == SmoothKind::curve && smoothed->curve_fallbacks > 0)
        os << ", " << smoothed->curve_fallbacks << " segment(s) kept straight";
    } else {
      os << "; smoothing failed: " << to_string(smoothed->status);
    }
  }
  os << '\n';
  return os.str();
}

/// Unbounded maps: a --start-world or --goal-world outside the map grows it with unknown cells
/// (grown_geometry), said on stderr, so that the query plans into unknown space.
OccupancyGrid grow_to_endpoints(OccupancyGrid map, const PlanOptions& o) {
  const GridGeometry& geo = map.geometry();
  std::vector<Point> outside;
  std::vector<std::string> named;
  for (const auto& [text, flag] :
       {std::pair{o.start_world, "--start-world"}, std::pair{o.goal_world, "--goal-world"}}) {
    if (text.empty())
      continue;
    const Point p = parse_point(text, flag, geo);
    if (!geo.to_cell(p)) {
      outside.push_back(p);
      named.push_back(std::string(flag) + " (" + text + ")");
    }
  }
  if (outside.empty())
    return map;
  const std::optional<GridGeometry> bigger = grown_geometry(geo, outside);
  std::string what = named.front();
  if (named.size() == 2)
    what += " and " + named.back();
  if (!bigger) {
    throw UsageError{what + (named.size() == 2 ? " lie" : " lies") +
                     " too far outside the map: a grid holding the map and " +
                     (named.size() == 2 ? "them" : "it") +
                     " would be more than a grid can index (with a one-cell border, fewer than "
                     "2^40 cells and at most 2^23 along each axis)"};
  }
  std::ostringstream os;
  const double r = bigger->resolution_m;
  os << "dsp: " << what << (named.size() == 2 ? " lie" : " lies")
     << " outside the map: it is grown with unknown cells from " << size_string(geo) << " to "
     << size_string(*bigger) << " cells (x [" << bigger->origin_m.x << ", "
     << bigger->origin_m.x + bigger->size_x * r << ") y [" << bigger->origin_m.y << ", "
     << bigger->origin_m.y + bigger->size_y * r << ")";
  if (!bigger->is_2d())
    os << " z [" << bigger->origin_m.z << ", " << bigger->origin_m.z + bigger->size_z * r << ")";
  os << "); cell indices in the output are the grown map's\n";
  std::fputs(os.str().c_str(), stderr);
  return map.grown(*bigger);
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
  check_endpoint_flags(o.start, o.start_world, "start", false);
  check_endpoint_flags(o.goal, o.goal_world, "goal", false);
  if (o.from_scratch && o.updates.empty())
    throw UsageError{"--from-scratch compares against --updates: give an update file"};
  if (!(o.max_time_s >= 0.0) || !std::isfinite(o.max_time_s))
    throw UsageError{"--max-time: expected a finite number of seconds >= 0 (0: no limit)"};
  if (o.every == 0)
    throw UsageError{"--every: must be at least 1"};
  if (o.output != "text" && o.output != "json") {
    throw UsageError{"--output: expected 'text' or 'json', got '" + o.output + "'"};
  }
  const CostParams params = to_params(o.cost);
  const std::optional<SmoothOptions> smoothing = smooth_options(o.smooth, o.smooth_spacing_m);

  const bool single = o.queries.empty() && o.scen.empty();
  OccupancyGrid map = load_map(o.map, o.memory);
  const GridGeometry loaded = map.geometry();
  if (single)
    map = grow_to_endpoints(std::move(map), o);
  const GridGeometry geo = map.geometry();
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
    check_endpoint_flags(o.start, o.start_world, "start", true);
    check_endpoint_flags(o.goal, o.goal_world, "goal", true);
    // One query given on the command line: a cell outside the map is a bad argument (in a
    // batch it is a result, start_out_of_map / goal_out_of_map, like any other).
    dsp::io::Query q;
    q.start = endpoint(o.start, o.start_world, "start", geo);
    q.goal = endpoint(o.goal, o.goal_world, "goal", geo);
    queries.push_back(q);
  }

  RaceOptions race;
  race.parallel = o.parallel;
  Planner planner;
  planner.set_crossing_bound(o.crossing_bound);
  planner.set_region_bound(o.region_bound);
  (void)planner.set_race_options(race);
  // --from-scratch keeps a copy of the map, and every incremental query but the last a planner
  // copy.
  const std::uint64_t map_bytes = map.memory_bytes();
  const std::uint64_t copies = o.updates.empty()    ? 0
                               : o.from_scratch     ? map_bytes
                               : queries.size() > 1 ? Planner::memory_estimate(map, params)
                                                    : 0;
  install_map(planner, std::move(map), params, o.map, o.memory, copies);

  std::vector<dsp::io::UpdateBatch> batches;
  if (!o.updates.empty()) {
    auto read = dsp::io::read_updates(o.updates, loaded);  // cells of the map as read
    if (!read)
      throw UsageError{read.error()};
    batches = std::move(read.value());
    // A map grown below its origin holds the read map's cells further on.
    const Cell shift = *cell_offset(geo, loaded);
    for (dsp::io::UpdateBatch& batch : batches) {
      for (CellUpdate& u : batch)
        u.cell = Cell{u.cell.x + shift.x, u.cell.y + shift.y, u.cell.z + shift.z};
    }
  }
  const std::size_t stages = 1 + batches.size();
  const bool staged = !o.updates.empty();
  if (single && !staged) {
    // A query typed on the command line with its start or goal in an obstacle is a mistake to
    // point out (in a batch, or before updates that may free the cell, it is a result).
    const std::string& map_name = o.map;
    for (const auto& [cell, flag] :
         {std::pair{queries.front().start, "--start"}, std::pair{queries.front().goal, "--goal"}}) {
      if (planner.grid().at(cell) == CellState::occupied) {
        throw UsageError{std::string(flag) + ": cell " + cell_text(cell, three_d) +
                         " is occupied in " + map_name};
      }
    }
  }
  const bool json = o.output == "json";

  std::vector<StageTotals> totals(stages);
  // The lines of every stage: printed stage by stage, each query in input order.
  std::vector<std::vector<std::string>> lines(stages, std::vector<std::string>(queries.size()));
  // A batch (--queries, --scen, --updates) shows its progress when stderr is a terminal.
  std::optional<Progress> progress;
  std::size_t done = 0;
  if (!single || staged)
    progress.emplace(queries.size() * stages, staged ? "plans" : "queries");
  const auto record = [&](std::size_t stage, std::size_t i, const PlanResult& r, double update_s,
                          const Planner& p) {
    if (progress)
      progress->update(++done);
    totals[stage].add(r, update_s, queries[i].optimal_length);
    std::optional<SmoothResult> smoothed;
    if (smoothing && r.ok())
      smoothed = smooth(p, r.cells, *smoothing);
    lines[stage][i] = format_result(
        queries[i], i, r, three_d, json, staged ? std::optional<std::size_t>(stage) : std::nullopt,
        update_s, smoothing ? &*smoothed : nullptr,
        clearance_note(r.status, p.grid(), queries[i].start, queries[i].goal, params));
    if (!staged) {  // a single stage streams
      const bool shown = progress && progress->active();
      if (shown)
        progress->erase();
      std::fputs(lines[stage][i].c_str(), stdout);
      if (shown)
        std::fflush(stdout);  // before the progress line is drawn again
      lines[stage][i].clear();
    }
  };
  const auto make_stop = [&o]() -> StopCondition {
    if (o.max_time_s <= 0.0)
      return {};
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(o.max_time_s);
    return [deadline] { return std::chrono::steady_clock::now() > deadline; };
  };
  const auto seconds_since = [](std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };

  if (!o.from_scratch) {
    // Incremental: one planner per query (a copy of the one whose cost layer is built), which
    // applies each batch with update_cells() and repairs its search with D* Lite.
    for (std::size_t i = 0; i < queries.size(); ++i) {
      const dsp::io::Query& q = queries[i];
      if (!staged) {  // consecutive queries to one goal share its search tree
        const PlanResult r = planner.plan(q.start, q.goal, make_stop());
        record(0, i, r, 0.0, planner);
        continue;
      }
      // The last query takes the built planner itself (no copy: with one query, none at all).
      Planner p = i + 1 == queries.size() ? std::move(planner) : planner;
      const PlanResult r0 = p.plan(q.start, q.goal, make_stop());
      record(0, i, r0, 0.0, p);
      for (std::size_t k = 0; k < batches.size(); ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        if (p.update_cells(batches[k]) != Status::ok)
          throw UsageError{o.updates + ": batch " + std::to_string(k + 1) + " was refused"};
        const double update_s = seconds_since(t0);
        const PlanResult rk = p.plan(make_stop());
        record(k + 1, i, rk, update_s, p);
      }
    }
  } else {
    // From scratch: every stage builds a new planner on the changed map (cost layer included)
    // and searches afresh for every query.
    OccupancyGrid current = planner.grid();
    for (std::size_t stage = 0; stage < stages; ++stage) {
      double update_s = 0.0;
      if (stage > 0) {
        for (const CellUpdate& u : batches[stage - 1])
          current.set(u.cell, u.state);
        const auto t0 = std::chrono::steady_clock::now();
        planner = Planner{};
        planner.set_crossing_bound(o.crossing_bound);
        planner.set_region_bound(o.region_bound);
        (void)planner.set_race_options(race);
        if (planner.set_map(current, params) != Status::ok)
          throw UsageError{o.map + ": the planner refused the map"};
        update_s = seconds_since(t0);
      }
      for (std::size_t i = 0; i < queries.size(); ++i) {
        const dsp::io::Query& q = queries[i];
        (void)planner.set_goal(q.goal);  // a fresh search even when the goal repeats
        const PlanResult r = planner.plan(q.start, q.goal, make_stop());
        record(stage, i, r, update_s, planner);
      }
    }
  }
  if (progress)
    progress->finish();
  if (staged) {
    for (const std::vector<std::string>& stage_lines : lines) {
      for (const std::string& line : stage_lines)
        std::fputs(line.c_str(), stdout);
    }
  }
  if (!json && (queries.size() > 1 || staged)) {
    for (std::size_t stage = 0; stage < stages; ++stage) {
      const StageTotals& t = totals[stage];
      if (staged)
        std::printf("stage %zu: ", stage);
      std::printf("%zu queries: %zu with a path, %zu without", queries.size(), t.ok, t.failed);
      if (queries.front().optimal_length)
        std::printf(", %zu differ from the published optimum", t.mismatched);
      std::printf("; planning time %.3f ms", t.plan_s * 1e3);
      if (stage > 0) {
        std::printf(
            ", %s %.3f ms", o.from_scratch ? "map rebuild" : "map update",
            1e3 * t.update_s / (o.from_scratch ? static_cast<double>(queries.size()) : 1.0));
      }
      std::printf("\n");
    }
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
  plan->add_option("--start-world", o->start_world,
                   "Start position x,y[,z] in metres; outside the map, the map is grown with "
                   "unknown cells to hold it");
  plan->add_option("--goal-world", o->goal_world,
                   "Goal position x,y[,z] in metres; outside the map, the map is grown with "
                   "unknown cells to hold it");
  plan->add_option("--queries", o->queries,
                   "File of queries: lines 'sx sy gx gy' or 'sx sy sz gx gy gz'");
  plan->add_option("--scen", o->scen, "Moving AI scenario file (.scen or .3dscen)");
  plan->add_option("--every", o->every, "Run every K-th query of --queries/--scen (first included)")
      ->capture_default_str();
  add_cost_options(*plan, o->cost);
  add_memory_option(*plan, o->memory);
  plan->add_option("--output", o->output, "text (a short summary) or json (one object per line)")
      ->capture_default_str();
  plan->add_option("--max-time", o->max_time_s,
                   "Stop a query after this many seconds (status 'interrupted'); 0: no limit")
      ->capture_default_str();
  plan->add_option("--updates", o->updates,
                   "File of map changes: lines 'x y state' or 'x y z state' (free, unknown, "
                   "occupied), batches separated by '---'; every query is planned on the map, "
                   "then replanned incrementally after each batch");
  plan->add_flag("--crossing-bound", o->crossing_bound,
                 "Count in the heuristic the unknown cells a path must cross (a breadth-first "
                 "search from the goal, a byte per cell): for goals behind unknown space, whose "
                 "searches otherwise expand every free cell on the goal's side");
  plan->add_flag("--region-bound", o->region_bound,
                 "Raise the heuristic by the region bound (the map's regions and the doors "
                 "between them, which see walls, detours and the unknown cells a path must "
                 "cross): for mines, where it cuts plans' expansions; its graph (0.5-0.7 s on "
                 "the 0.2 m mines) is made by a plan that has already done about as much work, "
                 "again after each change; costs are the same");
  plan->add_flag("--parallel", o->parallel,
                 "Race a plan's searches (the backward search, the forward search, a repair's "
                 "fresh search) on threads of their own instead of in turns: a raced plan takes "
                 "about the time of the first to finish, for up to three times its CPU time; "
                 "not with --region-bound; costs are the same");
  plan->add_option("--smooth", o->smooth,
                   "Also smooth every path: polyline (any-angle shortcuts through the path's cell "
                   "centres) or curve (a centripetal Catmull-Rom spline through them); both never "
                   "touch an occupied cell and never cost more than the grid path (JSON key "
                   "\"smoothed\")");
  plan->add_option("--smooth-spacing", o->smooth_spacing_m,
                   "With --smooth curve: distance between curve samples, metres (0: one cell)")
      ->capture_default_str();
  plan->add_flag("--from-scratch", o->from_scratch,
                 "With --updates: plan every stage with a new planner and a fresh search (the "
                 "baseline for the incremental replanning)");
  return Command{plan, [o] { return run_plan(*o); }};
}

}  // namespace dsp::cli
