// Unbounded maps: what growing a map into unknown space costs after a plan.
// In one process: read the map, set_map, plan the query, then for each point of --points
// Planner::grow_to_include(point) (timed), the planner's memory, and a replan from the same start
// to the same goal (timed). With --check 1 (the default) a fresh planner on the grown grid plans
// the same query after each growth; the costs must agree to 1e-9 relative (else exit status 1).
//
//   dsp_grow_bench --map build/mines/mine_0.2.bt --start 5,140.9,4 --goal 361.74,476.89,4
//                  --points "700,476.89,4;-300,-200,4;361.74,476.89,60" [--check 1]
//
// Points and endpoints are world positions in metres (x,y[,z]; a 2D map ignores z).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/planner.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool parse_point(const std::string& text, dsp::Point& p) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double d = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || !std::isfinite(d))
      return false;
    v.push_back(d);
  }
  if (v.size() != 2 && v.size() != 3)
    return false;
  p = dsp::Point{v[0], v[1], v.size() == 3 ? v[2] : 0.0};
  return true;
}

int usage(const char* why) {
  std::fprintf(stderr,
               "dsp_grow_bench: %s\nusage: dsp_grow_bench --map FILE --start x,y[,z] --goal "
               "x,y[,z] --points \"x,y[,z];...\" [--check 0|1]\n",
               why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string map, start_text, goal_text, points_text;
  bool check = true;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--map")
      map = value;
    else if (flag == "--start")
      start_text = value;
    else if (flag == "--goal")
      goal_text = value;
    else if (flag == "--points")
      points_text = value;
    else if (flag == "--check")
      check = value != "0";
    else
      return usage(("unknown flag " + flag).c_str());
  }
  if (argc % 2 == 0)
    return usage("every flag takes a value");
  dsp::Point start, goal;
  if (map.empty() || !parse_point(start_text, start) || !parse_point(goal_text, goal))
    return usage("give --map, --start and --goal");
  std::vector<dsp::Point> points;
  std::stringstream ss(points_text);
  std::string item;
  while (std::getline(ss, item, ';')) {
    dsp::Point p;
    if (!parse_point(item, p))
      return usage(("--points: bad point '" + item + "'").c_str());
    points.push_back(p);
  }

  auto t0 = Clock::now();
  auto read = dsp::io::read_map(map);
  if (!read) {
    std::fprintf(stderr, "dsp_grow_bench: %s\n", read.error().c_str());
    return 2;
  }
  const double read_s = seconds_since(t0);
  dsp::Planner planner;
  t0 = Clock::now();
  if (planner.set_map(std::move(read.value())) != dsp::Status::ok)
    return usage("the planner refused the map");
  const double setup_s = seconds_since(t0);
  const auto cells = [&](dsp::Cell& s, dsp::Cell& g) {
    const dsp::GridGeometry& geo = planner.grid().geometry();
    const auto a = geo.to_cell(start), b = geo.to_cell(goal);
    if (!a || !b)
      return false;
    s = *a;
    g = *b;
    return true;
  };
  dsp::Cell s, g;
  if (!cells(s, g))
    return usage("--start and --goal must lie in the map");
  const dsp::PlanResult first = planner.plan(s, g);
  const dsp::GridGeometry& geo0 = planner.grid().geometry();
  std::printf(
      "map %s: %d x %d x %d cells; read %.3f s, set_map %.3f s; plan %s, cost %.6f, %llu "
      "expansions, %.3f s; planner %.1f MB\n",
      map.c_str(), geo0.size_x, geo0.size_y, geo0.size_z, read_s, setup_s,
      std::string(dsp::to_string(first.status)).c_str(), first.cost,
      static_cast<unsigned long long>(first.stats.expansions), first.stats.elapsed_s,
      static_cast<double>(planner.memory_bytes()) / 1e6);
  int failures = 0;
  for (const dsp::Point& p : points) {
    const dsp::Point one[1] = {p};
    t0 = Clock::now();
    const dsp::Status st = planner.grow_to_include(one);
    const double grow_s = seconds_since(t0);
    const dsp::GridGeometry& geo = planner.grid().geometry();
    std::printf(
        "grow to (%g, %g, %g): %s in %.3f s, now %d x %d x %d = %.3g cells, planner %.1f "
        "MB",
        p.x, p.y, p.z, std::string(dsp::to_string(st)).c_str(), grow_s, geo.size_x, geo.size_y,
        geo.size_z, static_cast<double>(geo.cell_count()),
        static_cast<double>(planner.memory_bytes()) / 1e6);
    // The planner keeps its start and goal cells' world positions; a point on a cell's border
    // may fall in the neighbouring cell of the moved origin, so the fresh planner is given the
    // planner's own cells, not the points' cells again.
    if (st != dsp::Status::ok || !planner.start() || !planner.goal()) {
      std::printf("\n");
      ++failures;
      continue;
    }
    const dsp::PlanResult r = planner.plan();
    std::printf("; replan %s, cost %.6f, %llu expansions, %.3f s",
                std::string(dsp::to_string(r.status)).c_str(), r.cost,
                static_cast<unsigned long long>(r.stats.expansions), r.stats.elapsed_s);
    if (check) {
      dsp::Planner fresh;
      const bool set = fresh.set_map(planner.grid(), planner.params()) == dsp::Status::ok;
      const dsp::PlanResult f =
          set ? fresh.plan(*planner.start(), *planner.goal()) : dsp::PlanResult{};
      const bool same = set && f.status == r.status &&
                        (!r.ok() || std::abs(f.cost - r.cost) <= 1e-9 * std::max(1.0, f.cost));
      std::printf("; fresh planner %s, cost %.6f: %s",
                  std::string(dsp::to_string(f.status)).c_str(), f.cost,
                  same ? "same" : "DIFFERENT");
      failures += same ? 0 : 1;
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  return failures == 0 ? 0 : 1;
}
