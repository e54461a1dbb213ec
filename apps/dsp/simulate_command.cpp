// `dsp simulate`: a robot with a simulated range sensor explores a ground-truth map, replanning
// incrementally (dsp::sim::run_mission), and reports what happened.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/render.hpp"
#include "dsp/sim/mission.hpp"

namespace dsp::cli {
namespace {

struct SimulateOptions {
  std::string truth, prior;
  std::string start, goal, start_world, goal_world;
  double sensor_range = sim::MissionOptions{}.sensor_range_cells;
  std::int64_t max_steps = 0;
  std::string baseline = "dsp";
  CostOptions cost;
  MemoryOptions memory;
  std::string output = "text";
  std::string render;  ///< PNG of the robot's final map with the travelled and planned paths
  PictureOptions picture;
  std::string smooth;  ///< "", "polyline" or "curve": smooth the travelled path
  double smooth_spacing_m = 0.0;
};

nlohmann::ordered_json cell_json(const Cell& c, bool three_d) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array({c.x, c.y});
  if (three_d)
    j.push_back(c.z);
  return j;
}

/// A finite number, or null (JSON has no infinity).
nlohmann::ordered_json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

int run_simulate(const SimulateOptions& o) {
  if (o.output != "text" && o.output != "json") {
    throw UsageError{"--output: expected 'text' or 'json', got '" + o.output + "'"};
  }
  const std::optional<sim::Baseline> baseline = sim::parse_baseline(o.baseline);
  if (!baseline) {
    throw UsageError{"--baseline: expected dsp, dstar-lite, no-risk or no-unknown, got '" +
                     o.baseline + "'"};
  }
  if (!(o.sensor_range > 0.0) || !std::isfinite(o.sensor_range)) {
    throw UsageError{"--sensor-range: must be a positive number of cells"};
  }
  if (o.max_steps < 0)
    throw UsageError{"--max-steps: must not be negative (0: 20 x (sx + sy + sz))"};
  check_endpoint_flags(o.start, o.start_world, "start", true);
  check_endpoint_flags(o.goal, o.goal_world, "goal", true);
  const CostParams params = to_params(o.cost);
  check_picture_options(o.picture);
  const std::optional<SmoothOptions> smoothing = smooth_options(o.smooth, o.smooth_spacing_m);

  const OccupancyGrid truth = load_map(o.truth, o.memory);
  const GridGeometry& geo = truth.geometry();
  const bool three_d = !geo.is_2d();
  check_robot_radius(params, geo, o.truth);
  std::optional<OccupancyGrid> prior;
  if (!o.prior.empty()) {
    prior = load_map(o.prior, o.memory);
    const GridGeometry& pg = prior->geometry();
    if (!(pg == geo)) {
      std::ostringstream os;
      os << "--prior: " << o.prior << " has " << size_string(pg) << " cells (resolution "
         << pg.resolution_m << " m), the truth " << o.truth << " has " << size_string(geo)
         << " cells (resolution " << geo.resolution_m
         << " m): they must have the same size, resolution and origin";
      throw UsageError{os.str()};
    }
  }

  // The mission keeps the truth, the prior, the robot's map and the planner's copy of it.
  (void)require_memory(o.truth, geo, 3 * geo.cell_count(), o.memory);

  sim::MissionOptions mission;
  mission.start = endpoint(o.start, o.start_world, "start", geo);
  mission.goal = endpoint(o.goal, o.goal_world, "goal", geo);
  if (truth.at(mission.start) != CellState::free) {
    throw UsageError{"--start: cell " + cell_text(mission.start, three_d) + " is " +
                     (truth.at(mission.start) == CellState::occupied ? "occupied" : "unknown") +
                     " in the truth " + o.truth};
  }
  mission.sensor_range_cells = o.sensor_range;
  mission.max_steps = o.max_steps;
  mission.cost = params;
  mission.baseline = *baseline;

  const bool json = o.output == "json";
  // --html: every replan's changes, the robot's position and its plan, grouped into stages after
  // the mission.
  struct Step {
    std::vector<CellUpdate> changes;
    std::size_t track_points = 1;  ///< trajectory cells up to the robot's position
    std::vector<Cell> plan;
    Status status = Status::ok;
    double cost = 0.0;
  };
  std::vector<Step> steps;
  Progress progress(0, "steps");
  std::size_t moves = 0;
  Cell last_position = mission.start;
  const auto record = [&](const sim::StepRecord& s) {
    if (!(s.position == last_position))
      ++moves;
    last_position = s.position;
    progress.update(moves, moves + (s.path.empty() ? 0 : s.path.size() - 1));
    if (o.picture.html.empty())
      return;
    Step st;
    st.changes.assign(s.changes.begin(), s.changes.end());
    st.track_points = moves + 1;
    st.plan.assign(s.path.begin(), s.path.end());
    st.status = s.plan_status;
    st.cost = s.path_cost;
    steps.push_back(std::move(st));
  };
  sim::StepCallback on_step = record;
  if (json) {
    on_step = [three_d, record](const sim::StepRecord& s) {
      record(s);
      const nlohmann::ordered_json line = {
          {"step", s.step},
          {"position", cell_json(s.position, three_d)},
          {"changed", s.changed},
          {"plan", std::string(to_string(s.plan_status))},
          {"replan_time_s", s.replan_time_s},
          {"expansions", s.expansions},
          {"path_cells", s.path.size()},
          {"path_cost", s.path_cost},
          {"obstacle_cells_on_path", s.obstacle_cells_on_path},
      };
      std::cout << line.dump() << '\n';
    };
  }

  sim::MissionResult r;
  try {
    r = sim::run_mission(truth, prior, mission, on_step);
  } catch (const std::bad_alloc&) {
    std::ostringstream os;
    os << o.truth << ": not enough memory to simulate on " << geo.cell_count()
       << " cells (the planner keeps about 3 bytes per cell, plus 8 for every cell a "
          "search touches)";
    throw UsageError{os.str()};
  }
  progress.finish();
  if (r.status == sim::MissionStatus::invalid_input)
    throw UsageError{r.message};

  const Cell end = r.trajectory.back();
  // --smooth: the travelled cells smoothed over the robot's final map with the mission's cost
  // parameters (what a robot following shortcuts of the same cells would travel).
  std::optional<SmoothResult> smoothed;
  if (smoothing) {
    const std::vector<double> costs = cell_costs(r.final_map, r.params);
    smoothed = smooth(CostView{geo, costs}, r.trajectory, *smoothing);
  }
  std::string pictures;
  if (!o.render.empty() || !o.picture.ply.empty()) {
    // The robot's final map; the first plan, the last plan when the robot did not arrive, and
    // the travelled path.
    // Drawn in this order, so the travelled path lies on top.
    std::vector<dsp::io::RenderPath> paths;
    if (r.first_path.size() > 1)
      paths.push_back({r.first_path, dsp::io::path_colour(1), "first plan", true, {}});
    if (r.status != sim::MissionStatus::reached && r.last_path.size() > 1)
      paths.push_back({r.last_path, dsp::io::path_colour(2), "last plan", true, {}});
    paths.push_back({r.trajectory, dsp::io::path_colour(0), "travelled", true, {}});
    if (smoothed && smoothed->ok()) {
      dsp::io::RenderPath q;
      q.line = smoothed->vertices;
      q.colour = dsp::io::Rgb{20, 170, 60};
      q.label = "travelled, smoothed";
      paths.push_back(std::move(q));
    }
    pictures = write_pictures(r.final_map, paths, o.render, o.picture, o.truth, r.params);
  }
  if (!o.picture.html.empty()) {
    // At most kMaxStages stages of consecutive replans; each shows the cells its replans changed,
    // the robot's track so far and the last of its plans.
    constexpr std::size_t kMaxStages = 200;
    const std::size_t group =
        std::max<std::size_t>(1, (steps.size() + kMaxStages - 1) / kMaxStages);
    std::vector<dsp::io::HtmlStage> stages;
    dsp::io::HtmlPath track;
    track.cells = r.trajectory;
    track.colour = dsp::io::path_colour(0);
    track.kind = dsp::io::HtmlPathKind::track;
    track.label = "travelled";
    std::vector<dsp::io::HtmlPath> page_paths;
    for (std::size_t first = 0; first < steps.size(); first += group) {
      const std::size_t stop = std::min(steps.size(), first + group);
      dsp::io::HtmlStage stage;
      stage.label = stop - first == 1
                        ? "replan " + std::to_string(first)
                        : "replans " + std::to_string(first) + " to " + std::to_string(stop - 1);
      for (std::size_t k = first; k < stop; ++k)
        stage.changes.insert(stage.changes.end(), steps[k].changes.begin(), steps[k].changes.end());
      const Step& last = steps[stop - 1];
      dsp::io::HtmlPath plan;
      plan.cells = last.plan.empty() ? std::vector<Cell>{last_position, mission.goal} : last.plan;
      plan.colour = dsp::io::path_colour(2);
      plan.label = "plan at this stage";
      plan.stage = static_cast<std::int32_t>(stages.size());
      plan.status = std::string(to_string(last.status));
      if (!last.plan.empty())
        plan.cost = last.cost;
      page_paths.push_back(std::move(plan));
      track.points_at_stage.push_back(static_cast<std::uint32_t>(last.track_points));
      stages.push_back(std::move(stage));
    }
    if (!track.points_at_stage.empty())
      track.points_at_stage.back() = static_cast<std::uint32_t>(r.trajectory.size());
    track.length_m = r.travelled * geo.resolution_m;
    track.status = std::string(to_string(r.status));
    if (r.first_path.size() > 1) {
      dsp::io::HtmlPath first;
      first.cells = r.first_path;
      first.colour = dsp::io::path_colour(1);
      first.label = "first plan";
      first.status = "ok";
      page_paths.insert(page_paths.begin(), std::move(first));
    }
    page_paths.push_back(std::move(track));
    if (smoothed && smoothed->ok()) {
      dsp::io::HtmlPath q;
      q.line = smoothed->vertices;
      q.colour = dsp::io::Rgb{20, 170, 60};
      q.kind = dsp::io::HtmlPathKind::smoothed;
      q.label = "travelled, smoothed";
      q.stage = static_cast<std::int32_t>(stages.size()) - 1;
      q.cost = smoothed->cost;
      q.length_m = smoothed->length_m;
      page_paths.push_back(std::move(q));
    }
    const OccupancyGrid first_map = prior ? *prior : OccupancyGrid(geo, CellState::unknown);
    std::ostringstream note;
    note << "mission " << cell_text(mission.start, three_d) << " -> "
         << cell_text(mission.goal, three_d) << ": " << to_string(r.status) << " after " << r.steps
         << " steps, " << r.replans << " replans, " << r.collisions << " collisions; baseline "
         << to_string(r.baseline) << ", sensor range " << mission.sensor_range_cells << " cells";
    const std::string page =
        write_page(first_map, stages, page_paths, o.picture, o.truth, r.params, {note.str()});
    pictures += (pictures.empty() ? "" : "; ") + page;
  }
  if (json) {
    nlohmann::ordered_json summary = {
        {"summary", true},
        {"status", std::string(to_string(r.status))},
        {"last_plan", std::string(to_string(r.last_plan_status))},
        {"baseline", std::string(to_string(r.baseline))},
        {"start", cell_json(mission.start, three_d)},
        {"goal", cell_json(mission.goal, three_d)},
        {"position", cell_json(end, three_d)},
        {"sensor_range", mission.sensor_range_cells},
        {"free_cost", r.params.free_cost},
        {"unknown_cost", r.params.unknown_cost},
        {"risk_radius", r.params.risk_radius_cells},
        {"risk_formula", std::string(to_string(r.params.risk_formula))},
        {"robot_radius_m", r.params.robot_radius_m},
        {"steps", r.steps},
        {"replans", r.replans},
        {"travelled", r.travelled},
        {"travelled_m", r.travelled * geo.resolution_m},
        {"collisions", r.collisions},
        {"min_clearance", number_or_null(r.min_clearance)},
        {"replan_time_median_s", r.replan_time_median_s},
        {"replan_time_max_s", r.replan_time_max_s},
        {"expansions", r.expansions},
        {"plans_through_obstacles", r.plans_through_obstacles},
        {"max_obstacle_cells_on_plan", r.max_obstacle_cells_on_plan},
    };
    if (smoothed) {
      summary["smoothed_status"] = std::string(to_string(smoothed->status));
      summary["smoothed_kind"] = std::string(to_string(smoothed->kind));
      summary["smoothed_travelled"] = smoothed->ok()
                                          ? nlohmann::ordered_json(smoothed->length_cells)
                                          : nlohmann::ordered_json(nullptr);
      summary["smoothed_travelled_m"] = smoothed->ok() ? nlohmann::ordered_json(smoothed->length_m)
                                                       : nlohmann::ordered_json(nullptr);
      summary["smoothed_vertices"] = smoothed->vertices.size();
    }
    if (!o.render.empty())
      summary["render"] = o.render;
    if (!o.picture.ply.empty())
      summary["ply"] = o.picture.ply;
    if (!o.picture.html.empty())
      summary["html"] = o.picture.html;
    std::cout << summary.dump() << '\n';
    std::cout.flush();
    return 0;
  }
  std::printf(
      "%s -> %s: %s at %s after %lld steps, travelled %.3f cells (%.3f m), %lld "
      "collisions\n",
      cell_text(mission.start, three_d).c_str(), cell_text(mission.goal, three_d).c_str(),
      std::string(to_string(r.status)).c_str(), cell_text(end, three_d).c_str(),
      static_cast<long long>(r.steps), r.travelled, r.travelled * geo.resolution_m,
      static_cast<long long>(r.collisions));
  if (smoothed && smoothed->ok()) {
    std::printf(
        "smoothed (%s) travelled %.3f cells (%.3f m), %zu vertices, cost %.6f (cells: "
        "%.6f)\n",
        std::string(to_string(smoothed->kind)).c_str(), smoothed->length_cells, smoothed->length_m,
        smoothed->vertices.size(), smoothed->cost, smoothed->input_cost);
  } else if (smoothed) {
    std::printf("smoothing the travelled path failed: %s\n",
                std::string(to_string(smoothed->status)).c_str());
  }
  std::printf("%zu replans: median %.3f ms, max %.3f ms, %llu expansions in all\n", r.replans,
              r.replan_time_median_s * 1e3, r.replan_time_max_s * 1e3,
              static_cast<unsigned long long>(r.expansions));
  std::printf("plans through obstacles: %zu (at most %zu truth-occupied cells on one plan)\n",
              r.plans_through_obstacles, r.max_obstacle_cells_on_plan);
  if (std::isfinite(r.min_clearance)) {
    std::printf("minimum clearance: %.3f cells (%.3f m)\n", r.min_clearance,
                r.min_clearance * geo.resolution_m);
  } else {
    std::printf("minimum clearance: no obstacle in the truth\n");
  }
  std::printf(
      "baseline %s: C_f %g, C_u %g, risk radius %d (%s), robot radius %g m; sensor range %g "
      "cells\n",
      std::string(to_string(r.baseline)).c_str(), r.params.free_cost, r.params.unknown_cost,
      r.params.risk_radius_cells, std::string(to_string(r.params.risk_formula)).c_str(),
      r.params.robot_radius_m, mission.sensor_range_cells);
  if (!pictures.empty())
    std::printf("%s\n", pictures.c_str());
  std::fflush(stdout);
  return 0;
}

}  // namespace

Command add_simulate_command(CLI::App& parent) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* app = parent.add_subcommand(
      "simulate", "Simulate a robot with a range sensor exploring a map while replanning");
  app->add_option("--truth", o->truth,
                  "Ground-truth map (any format dsp reads); truth-unknown cells are opaque and "
                  "off limits")
      ->required();
  app->add_option("--prior", o->prior,
                  "The robot's initial map, same geometry as the truth (default: all unknown)");
  app->add_option("--start", o->start, "Start cell X,Y or X,Y,Z");
  app->add_option("--goal", o->goal, "Goal cell X,Y or X,Y,Z");
  app->add_option("--start-world", o->start_world, "Start position x,y[,z] in metres");
  app->add_option("--goal-world", o->goal_world, "Goal position x,y[,z] in metres");
  app->add_option("--sensor-range", o->sensor_range, "Sensor range in cells")
      ->capture_default_str();
  app->add_option("--max-steps", o->max_steps,
                  "Move attempts before giving up; 0: 20 x (sx + sy + sz)")
      ->capture_default_str();
  app->add_option("--baseline", o->baseline,
                  "dsp (D*+), dstar-lite (unknown as free, no risk), no-risk, no-unknown")
      ->capture_default_str();
  add_cost_options(*app, o->cost);
  add_memory_option(*app, o->memory);
  app->add_option("--output", o->output,
                  "text (a summary) or json (one object per replan, then a summary object)")
      ->capture_default_str();
  app->add_option("--render", o->render,
                  "Write a PNG of the robot's final map (2D; a top-down view of 3D maps) with the "
                  "travelled path, the first plan and, unless the goal was reached, the last one");
  add_picture_options(*app, o->picture);
  app->add_option("--smooth", o->smooth,
                  "Also report the travelled path smoothed over the robot's final map: polyline "
                  "or curve (and draw it with --render)");
  app->add_option("--smooth-spacing", o->smooth_spacing_m,
                  "With --smooth curve: distance between curve samples, metres (0: one cell)")
      ->capture_default_str();
  return Command{app, [o] { return run_simulate(*o); }};
}

}  // namespace dsp::cli
