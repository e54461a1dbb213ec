// dsp.Planner and dsp.Result.
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include "bindings.hpp"
#include "dsp/planner.hpp"
#include "dsp/smooth.hpp"

namespace dsp::python {
namespace {

/// dsp.Smoothed: a smoothed path (dsp::smooth) as Python values; the fields of the CLI's JSON
/// "smoothed" object plus the smoother's own status.
struct Smoothed {
  std::string status;  ///< to_string(SmoothStatus): "ok", "blocked_segment", ...
  bool ok = false;
  std::string kind;                      ///< "polyline" or "curve"
  py::array_t<double> points;            ///< (N, 2|3), metres, start first
  py::array_t<double> cells_xyz;         ///< (N, 2|3), continuous cell units (a centre is x + 0.5)
  py::array_t<std::int64_t> path_index;  ///< see SmoothResult::path_index
  double cost = 0.0;
  double length_cells = 0.0;
  double length_m = 0.0;
  double input_cost = 0.0;
  bool improved = false;
  std::size_t curve_fallbacks = 0;
};

/// An (N, 2|3) array of the x, y (and z) of each element (Cell, Point, GridPoint).
template <class T, class V>
py::array_t<T> rows(const std::vector<V>& v, bool three_d) {
  const auto n = static_cast<py::ssize_t>(v.size());
  const py::ssize_t d = three_d ? 3 : 2;
  py::array_t<T> out({n, d});
  auto a = out.template mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const V& e = v[static_cast<std::size_t>(i)];
    a(i, 0) = static_cast<T>(e.x);
    a(i, 1) = static_cast<T>(e.y);
    if (three_d)
      a(i, 2) = static_cast<T>(e.z);
  }
  return out;
}

Smoothed make_smoothed(const SmoothResult& r, bool three_d) {
  Smoothed out;
  out.status = std::string(to_string(r.status));
  out.ok = r.ok();
  out.kind = std::string(to_string(r.kind));
  out.points = rows<double>(r.points, three_d);
  out.cells_xyz = rows<double>(r.vertices, three_d);
  out.path_index = py::array_t<std::int64_t>(static_cast<py::ssize_t>(r.path_index.size()));
  auto q = out.path_index.mutable_unchecked<1>();
  for (std::size_t i = 0; i < r.path_index.size(); ++i)
    q(static_cast<py::ssize_t>(i)) = static_cast<std::int64_t>(r.path_index[i]);
  out.cost = r.cost;
  out.length_cells = r.length_cells;
  out.length_m = r.length_m;
  out.input_cost = r.input_cost;
  out.improved = r.improved;
  out.curve_fallbacks = r.curve_fallbacks;
  return out;
}

/// smooth= / smooth_spacing= as options of dsp::smooth (nullopt for smooth=None), with the CLI's
/// messages for --smooth / --smooth-spacing under the argument names.
std::optional<SmoothOptions> smooth_options(const py::object& kind, double spacing_m,
                                            const std::string& kind_name = "smooth",
                                            const std::string& spacing_name = "smooth_spacing") {
  if (kind.is_none()) {
    if (spacing_m != 0.0)
      throw py::value_error(spacing_name + " needs " + kind_name + "='curve'");
    return std::nullopt;
  }
  if (!py::isinstance<py::str>(kind))
    throw py::type_error(kind_name + ": expected 'polyline', 'curve' or None");
  const std::string k = kind.cast<std::string>();
  SmoothOptions s;
  if (k == "polyline")
    s.kind = SmoothKind::polyline;
  else if (k == "curve")
    s.kind = SmoothKind::curve;
  else
    throw py::value_error(kind_name + ": expected 'polyline' or 'curve', got '" + k + "'");
  if (spacing_m != 0.0 && s.kind != SmoothKind::curve)
    throw py::value_error(spacing_name + " needs " + kind_name + "='curve'");
  s.spacing_m = spacing_m;
  if (!s.valid())
    throw py::value_error(spacing_name + ": expected a finite number of metres >= 0 (0: one cell)");
  return s;
}

/// dsp.Result: a plan's outcome as Python values. New fields
/// are a member here, a line in make_result() and a def_readonly in bind_planner().
struct Result {
  std::string status;  ///< to_string(Status): the CLI's JSON "status"
  bool ok = false;
  double cost = 0.0;
  double length_cells = 0.0;
  double length_m = 0.0;
  py::array_t<std::int32_t> cells;  ///< (N, 2|3), start first
  py::array_t<double> points;       ///< (N, 2|3), metres
  std::uint64_t expansions = 0;
  std::uint32_t safety_restarts = 0;
  std::uint32_t fresh_wins = 0;
  double time_s = 0.0;
  py::object smoothed = py::none();  ///< a Smoothed when plan(smooth=...) found a path
  std::string message;               ///< why an end lies in the robot's clearance, else empty
};

/// For start_in_clearance / goal_in_clearance: which end, and how far its nearest obstacle is.
std::string clearance_message(const Planner& p, const PlanResult& r) {
  if (r.status != Status::start_in_clearance && r.status != Status::goal_in_clearance)
    return "";
  const bool is_start = r.status == Status::start_in_clearance;
  const std::optional<Cell> c = is_start ? p.start() : p.goal();
  if (!c)
    return "";
  const double radius = p.params().robot_radius_m;
  std::ostringstream os;
  os << "the " << (is_start ? "start" : "goal") << " lies "
     << obstacle_distance_m(p.grid(), *c, radius) << " m from the nearest obstacle, within the "
     << "robot radius " << radius << " m";
  return os.str();
}

Result make_result(const PlanResult& r, bool three_d) {
  Result out;
  out.status = std::string(to_string(r.status));
  out.ok = r.ok();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  out.cost = r.ok() ? r.cost : kInf;
  out.length_cells = r.ok() ? r.length_cells : kInf;
  out.length_m = r.ok() ? r.length_m : kInf;
  out.cells = rows<std::int32_t>(r.cells, three_d);
  out.points = rows<double>(r.points, three_d);
  out.expansions = r.stats.expansions;
  out.safety_restarts = r.stats.safety_restarts;
  out.fresh_wins = r.stats.fresh_wins;
  out.time_s = r.stats.elapsed_s;
  return out;
}

std::string number_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

/// Integer coordinates of a cell argument (a sequence of 2 or 3 integers); ValueError otherwise.
std::vector<std::int64_t> coordinates(py::handle obj, const std::string& name) {
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj))
    throw py::type_error(name + ": expected a cell (x, y) or (x, y, z), got " +
                         std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  std::vector<std::int64_t> v;
  for (py::handle item : py::reinterpret_borrow<py::sequence>(obj)) {
    PyObject* index = PyNumber_Index(item.ptr());
    if (index == nullptr) {
      PyErr_Clear();
      throw py::value_error(name + ": cell indices must be integers, got " +
                            std::string(py::repr(obj)));
    }
    const long long x = PyLong_AsLongLong(index);
    Py_DECREF(index);
    if (x == -1 && PyErr_Occurred()) {
      PyErr_Clear();
      throw py::value_error(name + ": cell index out of range in " + std::string(py::repr(obj)));
    }
    v.push_back(x);
  }
  if (v.size() != 2 && v.size() != 3)
    throw py::value_error(name + ": expected (x, y) or (x, y, z), got " +
                          std::string(py::repr(obj)));
  return v;
}

/// The cell, or the CLI's message for a cell that is not in the map (no Python calls: runs
/// without the GIL).
std::variant<Cell, std::string> checked_cell(const std::vector<std::int64_t>& v,
                                             const std::string& name, const GridGeometry& g) {
  const bool three_d = !g.is_2d();
  if (three_d && v.size() != 3)
    return name + ": the map is 3D, give (x, y, z)";
  if (!three_d && v.size() != 2)
    return name + ": the map is 2D, give (x, y)";
  const auto fits = [](std::int64_t x) { return x >= INT32_MIN && x <= INT32_MAX; };
  Cell c;
  if (fits(v[0]) && fits(v[1]) && (v.size() == 2 || fits(v[2]))) {
    c = Cell{static_cast<std::int32_t>(v[0]), static_cast<std::int32_t>(v[1]),
             v.size() == 3 ? static_cast<std::int32_t>(v[2]) : 0};
    if (g.contains(c))
      return c;
  }
  std::ostringstream os;
  os << name << ": cell (" << v[0] << ',' << v[1];
  if (v.size() == 3)
    os << ',' << v[2];
  os << ") is outside the map, which has " << size_string(g) << " cells";
  return os.str();
}

/// World coordinates (2 or 3 finite numbers); ValueError otherwise.
std::vector<double> world_point(py::handle obj, const std::string& name) {
  std::vector<double> v;
  try {
    v = obj.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
    throw py::type_error(name + ": expected a point (x, y) or (x, y, z) in metres, got " +
                         std::string(py::repr(obj)));
  }
  if (v.size() != 2 && v.size() != 3)
    throw py::value_error(name + ": expected (x, y) or (x, y, z), got " +
                          std::string(py::repr(obj)));
  for (const double x : v) {
    if (!std::isfinite(x))
      throw py::value_error(name + ": " + number_text(x) + " is not a finite number");
  }
  return v;
}

/// The cell containing a world point, or the CLI's message naming the map's extent.
std::variant<Cell, std::string> checked_world(const std::vector<double>& v, const std::string& name,
                                              const GridGeometry& g) {
  if (!g.is_2d() && v.size() != 3)
    return name + ": the map is 3D, give (x, y, z)";
  if (g.is_2d() && v.size() != 2)
    return name + ": the map is 2D, give (x, y)";
  const Point p{v[0], v[1], v.size() == 3 ? v[2] : g.to_world(Cell{}).z};
  if (const std::optional<Cell> c = g.to_cell(p))
    return *c;
  std::ostringstream os;
  const double r = g.resolution_m;
  os << name << ": (" << v[0] << ", " << v[1];
  if (v.size() == 3)
    os << ", " << v[2];
  os << ") is outside the map, which spans x [" << g.origin_m.x << ", "
     << g.origin_m.x + g.size_x * r << ") y [" << g.origin_m.y << ", "
     << g.origin_m.y + g.size_y * r << ")";
  if (!g.is_2d())
    os << " z [" << g.origin_m.z << ", " << g.origin_m.z + g.size_z * r << ")";
  return os.str();
}

std::string megabytes(std::uint64_t bytes) {
  std::ostringstream os;
  os.precision(1);
  os << std::fixed << static_cast<double>(bytes) / 1e6 << " MB";
  return os.str();
}

/// max_time in seconds (None: no limit); ValueError unless a finite number > 0.
std::optional<double> max_time_s(const py::object& max_time) {
  if (max_time.is_none())
    return std::nullopt;
  const double s = max_time.cast<double>();
  if (!std::isfinite(s) || s <= 0.0)
    throw py::value_error("max_time: expected a finite number of seconds > 0, got " +
                          number_text(s));
  return s;
}

/// A stop condition true `seconds` from now (none without a limit). Called once the planner's
/// mutex is held, so waiting for another thread's call does not count.
StopCondition deadline_after(const std::optional<double>& seconds) {
  if (!seconds)
    return {};
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(*seconds);
  return [deadline] { return std::chrono::steady_clock::now() > deadline; };
}

py::object cell_tuple(const std::optional<Cell>& c, bool three_d) {
  if (!c)
    return py::none();
  return three_d ? py::make_tuple(c->x, c->y, c->z) : py::make_tuple(c->x, c->y);
}

/// dsp.Planner. Every call releases the GIL and then takes the planner's mutex (never the
/// reverse, and the GIL is never taken while the mutex is held), so two planners run in parallel
/// and one planner used from two threads serialises its calls instead of racing.
class PyPlanner {
  /// Runs f without the GIL and with the planner's mutex.
  template <class F>
  auto locked(F&& f) {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    // After an allocation failure during an update the C++ planner holds no map (its
    // documented state); nothing else empties it. RuntimeError: the planner is unusable.
    if (!planner_.has_map())
      throw std::runtime_error("the planner holds no map: an earlier update ran out of memory");
    return f();
  }

  /// Runs `body` (which plans, or sets `error` and returns nullopt) without the GIL; converts.
  /// With `smoothing`, a found path is smoothed on the same map before the mutex is released.
  template <class F>
  Result run(F&& body, const std::optional<SmoothOptions>& smoothing) {
    std::string error;
    std::optional<PlanResult> r;
    std::optional<SmoothResult> sm;
    bool three_d = false;
    std::string message;
    locked([&] {
      three_d = !planner_.grid().geometry().is_2d();
      r = body(error);
      if (r)
        message = clearance_message(planner_, *r);
      if (r && r->ok() && smoothing)
        sm = dsp::smooth(planner_, r->cells, *smoothing);
      return 0;
    });
    if (!r)
      throw py::value_error(error);
    Result out = make_result(*r, three_d);
    out.message = std::move(message);
    if (sm)
      out.smoothed = py::cast(make_smoothed(*sm, three_d));
    return out;
  }

 public:
  PyPlanner(const Grid& grid, double free_cost, double unknown_cost, std::int64_t risk_radius,
            const std::string& risk_formula, bool crossing_bound, double robot_radius,
            bool region_bound) {
    CostParams params;
    params.robot_radius_m = robot_radius;
    params.free_cost = free_cost;
    params.unknown_cost = unknown_cost;
    params.risk_radius_cells = static_cast<std::int32_t>(
        std::clamp<std::int64_t>(risk_radius, -1, CostParams::kMaxRiskRadius + 1));
    if (risk_formula == "released") {
      params.risk_formula = RiskFormula::released;
    } else if (risk_formula == "paper") {
      params.risk_formula = RiskFormula::paper;
    } else {
      throw py::value_error("risk_formula: expected 'released' or 'paper', got '" + risk_formula +
                            "'");
    }
    if (!std::isfinite(robot_radius) || robot_radius < 0.0) {
      std::ostringstream os;
      os << "robot_radius: expected a finite number of metres >= 0, got " << robot_radius;
      throw py::value_error(os.str());
    }
    if (params.validate() != Status::ok) {
      std::ostringstream os;
      os << "invalid cost parameters: need 0 < free_cost <= unknown_cost (finite) and "
         << "0 <= risk_radius <= " << CostParams::kMaxRiskRadius << "; got free " << free_cost
         << ", unknown " << unknown_cost << ", radius " << risk_radius;
      throw py::value_error(os.str());
    }
    OccupancyGrid copy = copy_for_planner(grid, "grid");
    const GridGeometry geo = copy.geometry();
    if (params.validate(geo) != Status::ok) {
      std::ostringstream os;
      os << "robot_radius: " << robot_radius << " m is more than "
         << CostParams::kMaxRobotRadiusCells << " cells of the grid (resolution "
         << geo.resolution_m << " m)";
      throw py::value_error(os.str());
    }
    const std::uint64_t need = Planner::memory_estimate(copy, params);
    Status st;
    {
      py::gil_scoped_release release;
      planner_.set_crossing_bound(crossing_bound);
      planner_.set_region_bound(region_bound);
      st = planner_.set_map(std::move(copy), params);
    }
    if (st == Status::out_of_memory) {
      raise_memory_error("not enough memory to plan on " + std::to_string(geo.cell_count()) +
                         " cells (about " + megabytes(need) + ")");
    }
    if (st != Status::ok)
      throw py::value_error("grid: the planner refused the map (" + std::string(to_string(st)) +
                            ")");
  }

  Result plan(const py::object& start, const py::object& goal, const py::object& max_time,
              const py::object& smooth, double smooth_spacing) {
    const std::optional<SmoothOptions> smoothing = smooth_options(smooth, smooth_spacing);
    std::optional<std::vector<std::int64_t>> s, g;
    if (!start.is_none())
      s = coordinates(start, "start");
    if (!goal.is_none())
      g = coordinates(goal, "goal");
    const std::optional<double> limit = max_time_s(max_time);
    return run(
        [&](std::string& error) -> std::optional<PlanResult> {
          const GridGeometry& geo = planner_.grid().geometry();
          std::optional<Cell> sc, gc;
          for (auto [v, name, out] : {std::tuple{&s, "start", &sc}, std::tuple{&g, "goal", &gc}}) {
            if (!*v)
              continue;
            auto c = checked_cell(**v, name, geo);
            if (auto* e = std::get_if<std::string>(&c)) {
              error = *e;
              return std::nullopt;
            }
            *out = std::get<Cell>(c);
          }
          return plan_locked(sc, gc, deadline_after(limit));
        },
        smoothing);
  }

  /// Unbounded maps: world points outside the map grow it with unknown cells first
  /// (Planner::grow_to_include), as `dsp plan --start-world/--goal-world` does. False, with the
  /// CLI's message in `error`, when they lie too far for a grid (or growing ran out of memory).
  bool grow_to_points(const std::vector<double>& s, const std::vector<double>& g,
                      std::string& error) {
    const GridGeometry& geo = planner_.grid().geometry();
    std::vector<Point> outside;
    std::string named;
    for (const auto& [v, name] : {std::pair{&s, "start_m"}, std::pair{&g, "goal_m"}}) {
      if (v->size() != (geo.is_2d() ? 2u : 3u))
        continue;  // checked_world says why
      const Point p{(*v)[0], (*v)[1], v->size() == 3 ? (*v)[2] : geo.to_world(Cell{}).z};
      if (geo.to_cell(p))
        continue;
      std::ostringstream os;
      os << (named.empty() ? "" : " and ") << name << " (" << (*v)[0] << ", " << (*v)[1];
      if (v->size() == 3)
        os << ", " << (*v)[2];
      os << ")";
      named += os.str();
      outside.push_back(p);
    }
    if (outside.empty())
      return true;
    const bool both = outside.size() == 2;
    if (!grown_geometry(geo, outside)) {
      error = named + (both ? " lie" : " lies") + " too far outside the map: a grid holding the " +
              "map and " + (both ? "them" : "it") +
              " would be more than a grid can index (with a one-cell border, fewer than 2^40 "
              "cells and at most 2^23 along each axis)";
      return false;
    }
    const Status st = planner_.grow_to_include(outside);
    if (st != Status::ok) {
      error = named + ": growing the map failed: " + std::string(to_string(st));
      return false;
    }
    return true;
  }

  Result plan_world(const py::object& start_m, const py::object& goal_m, const py::object& max_time,
                    const py::object& smooth, double smooth_spacing) {
    const std::optional<SmoothOptions> smoothing = smooth_options(smooth, smooth_spacing);
    const std::vector<double> s = world_point(start_m, "start_m");
    const std::vector<double> g = world_point(goal_m, "goal_m");
    const std::optional<double> limit = max_time_s(max_time);
    return run(
        [&](std::string& error) -> std::optional<PlanResult> {
          if (!grow_to_points(s, g, error))
            return std::nullopt;
          const GridGeometry& geo = planner_.grid().geometry();
          auto sc = checked_world(s, "start_m", geo);
          auto gc = checked_world(g, "goal_m", geo);
          for (auto* c : {&sc, &gc}) {
            if (auto* e = std::get_if<std::string>(c)) {
              error = *e;
              return std::nullopt;
            }
          }
          return plan_locked(std::get<Cell>(sc), std::get<Cell>(gc), deadline_after(limit));
        },
        smoothing);
  }

  /// Smooths a path given as an (N, 2|3) integer array of cells on the current map.
  Smoothed smooth_cells(const py::object& cells_obj, const py::object& kind, double spacing_m) {
    std::optional<SmoothOptions> options =
        smooth_options(kind.is_none() ? py::str("polyline") : kind, spacing_m, "kind", "spacing");
    py::array cells = py::array::ensure(cells_obj);
    if (!cells) {
      PyErr_Clear();
      throw py::type_error("smooth: expected an (N, 2|3) integer array of cells");
    }
    if (cells.dtype().kind() != 'i' && cells.dtype().kind() != 'u')
      throw py::value_error("cells: expected integer cell indices, got dtype " +
                            std::string(py::str(cells.dtype())));
    if (cells.ndim() != 2 || (cells.shape(1) != 2 && cells.shape(1) != 3))
      throw py::value_error("cells: expected shape (N, 2) or (N, 3), got " +
                            std::string(py::str(cells.attr("shape"))));
    auto c = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(cells);
    if (!c)
      throw py::error_already_set();
    const py::ssize_t n = cells.shape(0);
    const py::ssize_t d = cells.shape(1);
    std::vector<std::int64_t> coords(c.data(), c.data() + n * d);
    std::optional<SmoothResult> sm;
    bool three_d = false;
    const std::string error = locked([&]() -> std::string {
      const GridGeometry& geo = planner_.grid().geometry();
      three_d = !geo.is_2d();
      if (d != (three_d ? 3 : 2))
        return "cells: expected shape (N, " + std::to_string(three_d ? 3 : 2) + ") for a " +
               (three_d ? "3D" : "2D") + " map, got (N, " + std::to_string(d) + ")";
      std::vector<Cell> path(static_cast<std::size_t>(n));
      constexpr std::int64_t kLo = std::numeric_limits<std::int32_t>::min();
      constexpr std::int64_t kHi = std::numeric_limits<std::int32_t>::max();
      for (py::ssize_t i = 0; i < n; ++i) {
        Cell& cell = path[static_cast<std::size_t>(i)];
        const std::int64_t* v = coords.data() + i * d;
        // Out-of-range values become a cell outside the map (status cell_out_of_map).
        cell.x = static_cast<std::int32_t>(std::clamp(v[0], kLo, kHi));
        cell.y = static_cast<std::int32_t>(std::clamp(v[1], kLo, kHi));
        cell.z = three_d ? static_cast<std::int32_t>(std::clamp(v[2], kLo, kHi)) : 0;
      }
      sm = dsp::smooth(planner_, path, *options);
      return {};
    });
    if (!error.empty())
      throw py::value_error(error);
    return make_smoothed(*sm, three_d);
  }

  void set_endpoint(const py::object& cell, bool is_start) {
    const std::vector<std::int64_t> v = coordinates(cell, is_start ? "start" : "goal");
    const std::string error = locked([&]() -> std::string {
      auto c = checked_cell(v, is_start ? "start" : "goal", planner_.grid().geometry());
      if (auto* e = std::get_if<std::string>(&c))
        return *e;
      const Cell x = std::get<Cell>(c);
      if (is_start ? planner_.start() != x : planner_.goal() != x)
        (void)(is_start ? planner_.set_start(x) : planner_.set_goal(x));
      return {};
    });
    if (!error.empty())
      throw py::value_error(error);
  }

  void update_cells(const py::object& cells_obj, const py::object& states_obj) {
    py::array cells = py::array::ensure(cells_obj);
    py::array states = py::array::ensure(states_obj);
    if (!cells || !states) {
      PyErr_Clear();
      throw py::type_error(
          "update_cells: expected an (N, 2|3) integer array and an (N,) uint8 array");
    }
    const auto integral = [](const py::array& a) {
      return a.dtype().kind() == 'i' || a.dtype().kind() == 'u';
    };
    if (!integral(cells))
      throw py::value_error("cells: expected integer cell indices, got dtype " +
                            std::string(py::str(cells.dtype())));
    if (!integral(states))
      throw py::value_error(
          "states: expected integer states (uint8: FREE 0, UNKNOWN 1, "
          "OCCUPIED 2), got dtype " +
          std::string(py::str(states.dtype())));
    if (cells.ndim() != 2 || (cells.shape(1) != 2 && cells.shape(1) != 3))
      throw py::value_error("cells: expected shape (N, 2) or (N, 3), got " +
                            std::string(py::str(cells.attr("shape"))));
    if (states.ndim() != 1 || states.shape(0) != cells.shape(0))
      throw py::value_error("states: expected shape (" + std::to_string(cells.shape(0)) +
                            ",) to match cells, got " + std::string(py::str(states.attr("shape"))));
    auto c = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(cells);
    auto s = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(states);
    if (!c || !s)
      throw py::error_already_set();
    const py::ssize_t n = cells.shape(0);
    const py::ssize_t d = cells.shape(1);
    std::vector<std::int64_t> coords(c.data(), c.data() + n * d);
    std::vector<std::int64_t> values(s.data(), s.data() + n);
    for (py::ssize_t i = 0; i < n; ++i) {
      if (values[i] < 0 || values[i] > 2) {
        throw py::value_error("states[" + std::to_string(i) + "] is " + std::to_string(values[i]) +
                              "; cells must be FREE (0), UNKNOWN (1) or OCCUPIED (2)");
      }
    }
    Status st = Status::ok;
    const std::string error = locked([&]() -> std::string {
      const GridGeometry& geo = planner_.grid().geometry();
      std::vector<CellUpdate> updates(static_cast<std::size_t>(n));
      for (py::ssize_t i = 0; i < n; ++i) {
        const std::vector<std::int64_t> v(coords.begin() + i * d, coords.begin() + (i + 1) * d);
        auto cell = checked_cell(v, "cells[" + std::to_string(i) + "]", geo);
        if (auto* e = std::get_if<std::string>(&cell))
          return *e;
        updates[static_cast<std::size_t>(i)] =
            CellUpdate{std::get<Cell>(cell), static_cast<CellState>(values[i])};
      }
      st = planner_.update_cells(updates);
      return {};
    });
    if (!error.empty())
      throw py::value_error(error);
    check_update(st, "update_cells");
  }

  void update_map(const Grid& grid) {
    OccupancyGrid copy = copy_for_planner(grid, "grid");
    const Status st = locked([&] { return planner_.update_map(std::move(copy)); });
    if (st == Status::map_mismatch) {
      throw py::value_error(
          "update_map: the new grid must have the planner's resolution and dimensionality and an "
          "origin a whole number of cells away from the planner's");
    }
    check_update(st, "update_map");
  }

  py::array_t<double> cost_layer() {
    GridGeometry geo;
    auto costs = std::make_unique<std::vector<double>>();
    locked([&] {
      geo = planner_.grid().geometry();
      costs->resize(geo.cell_count());
      std::size_t i = 0;
      for (std::int32_t z = 0; z < geo.size_z; ++z)
        for (std::int32_t y = 0; y < geo.size_y; ++y)
          for (std::int32_t x = 0; x < geo.size_x; ++x)
            (*costs)[i++] = planner_.cell_cost(Cell{x, y, z});
      return 0;
    });
    std::vector<py::ssize_t> shape;
    if (!geo.is_2d())
      shape.push_back(geo.size_z);
    shape.push_back(geo.size_y);
    shape.push_back(geo.size_x);
    double* data = costs->data();
    py::capsule base(costs.get(), [](void* p) { delete static_cast<std::vector<double>*>(p); });
    costs.release();
    return py::array_t<double>(shape, data, base);
  }

  std::size_t memory_bytes() {
    return locked([&] { return planner_.memory_bytes() + planner_.grid().memory_bytes(); });
  }

  py::object endpoint(bool is_start) {
    std::optional<Cell> c;
    bool three_d = false;
    locked([&] {
      c = is_start ? planner_.start() : planner_.goal();
      three_d = !planner_.grid().geometry().is_2d();
      return 0;
    });
    return cell_tuple(c, three_d);
  }

  py::tuple shape() {
    const GridGeometry geo = locked([&] { return planner_.grid().geometry(); });
    return geo.is_2d() ? py::make_tuple(geo.size_y, geo.size_x)
                       : py::make_tuple(geo.size_z, geo.size_y, geo.size_x);
  }

 private:
  /// With the mutex held: moves start and goal when given (a new goal resets the search) and
  /// plans.
  PlanResult plan_locked(const std::optional<Cell>& start, const std::optional<Cell>& goal,
                         const StopCondition& stop) {
    if (start && planner_.start() != *start)
      (void)planner_.set_start(*start);
    if (goal && planner_.goal() != *goal)
      (void)planner_.set_goal(*goal);
    return planner_.plan(stop);
  }

  void check_update(Status st, const std::string& call) const {
    if (st == Status::out_of_memory)
      raise_memory_error(call + ": not enough memory (the planner was emptied)");
    if (st != Status::ok)
      throw py::value_error(call + ": refused (" + std::string(to_string(st)) + ")");
  }

  Planner planner_;
  std::mutex mutex_;
};

}  // namespace

void bind_planner(py::module_& m) {
  py::class_<Smoothed>(
      m, "Smoothed",
      R"doc(A smoothed path (Planner.smooth, or Result.smoothed after plan(smooth=...)): the CLI's
JSON "smoothed" object. ``points`` in world metres and ``cells_xyz`` in continuous cell units
(cell (x, y) spans [x, x+1) x [y, y+1), so a centre is x + 0.5), start first; ``cost`` is the
line integral of C(v) along it, never above ``input_cost`` (the input path's). ``status`` is
"ok" or why the smoother refused the input (then the arrays have no rows).
)doc")
      .def_readonly("status", &Smoothed::status, "\"ok\", or why the input was refused.")
      .def_readonly("ok", &Smoothed::ok, "True when status == 'ok'.")
      .def_readonly("kind", &Smoothed::kind, "\"polyline\" or \"curve\".")
      .def_readonly("points", &Smoothed::points, "(N, 2|3) float64 vertices in world metres.")
      .def_readonly("cells_xyz", &Smoothed::cells_xyz,
                    "(N, 2|3) float64 vertices in continuous cell units (a centre is x + 0.5).")
      .def_readonly("path_index", &Smoothed::path_index,
                    "Polyline: each vertex's index in the input path. Curve: the indices of the "
                    "polyline vertices it passes through.")
      .def_readonly("cost", &Smoothed::cost, "Line integral of C(v) along the vertices.")
      .def_readonly("length_cells", &Smoothed::length_cells, "Length in cell units.")
      .def_readonly("length_m", &Smoothed::length_m, "Length in metres.")
      .def_readonly("input_cost", &Smoothed::input_cost,
                    "Line integral along the input path (equal to the plan's cost for a plan).")
      .def_readonly("improved", &Smoothed::improved,
                    "False when the result is the input itself (nothing could be dropped).")
      .def_readonly("curve_fallbacks", &Smoothed::curve_fallbacks,
                    "Curve: pieces kept straight because the curve failed a check.")
      .def("__repr__", [](const Smoothed& r) {
        std::ostringstream os;
        os << "Smoothed(status='" << r.status << "', kind='" << r.kind << "', cost=" << r.cost
           << ", length_m=" << r.length_m << ", vertices=" << r.points.shape(0) << ")";
        return os.str();
      });

  py::class_<Result>(
      m, "Result",
      R"doc(The outcome of Planner.plan(). ``status`` is the CLI's JSON status: "ok" when a path was found,
otherwise "no_path", "start_occupied", "goal_occupied", "start_in_clearance" / "goal_in_clearance"
(the end is free or unknown but within robot_radius of an occupied cell; ``message`` says how
far), "interrupted" (max_time ran out: plan again to resume), "out_of_memory", "no_start" or
"no_goal". Without a path, ``cost`` and the
lengths are +inf and ``cells`` / ``points`` have no rows.
)doc")
      .def_readonly("status", &Result::status, "The status name, as in the CLI's JSON.")
      .def_readonly("ok", &Result::ok, "True when status == 'ok'.")
      .def_readonly("cost", &Result::cost, "Sum of the move costs along the path (+inf: none).")
      .def_readonly("length_cells", &Result::length_cells,
                    "Path length in cell units (the CLI's 'length'; +inf: none).")
      .def_readonly("length_m", &Result::length_m, "Path length in metres (+inf: none).")
      .def_readonly("cells", &Result::cells,
                    "int32 array (N, 2) or (N, 3): the path's cells (x, y[, z]), start first.")
      .def_readonly("points", &Result::points,
                    "float64 array (N, 2) or (N, 3): the cells' centres in metres.")
      .def_readonly("expansions", &Result::expansions, "Vertices expanded by this plan.")
      .def_readonly("safety_restarts", &Result::safety_restarts,
                    "Repairs abandoned for a fresh search by the safety net (0 normally).")
      .def_readonly("fresh_wins", &Result::fresh_wins,
                    "1 when a fresh search raced against the repair and finished first.")
      .def_readonly("time_s", &Result::time_s, "Wall time of the C++ search, seconds.")
      .def_readonly("message", &Result::message,
                    "For 'start_in_clearance' / 'goal_in_clearance': which end lies within the "
                    "robot radius of an obstacle and how far that obstacle is; '' otherwise.")
      .def_readonly("smoothed", &Result::smoothed,
                    "The smoothed path (a Smoothed) when plan() was called with smooth= and found "
                    "a path; None otherwise.")
      .def("__repr__", [](const Result& r) {
        std::ostringstream os;
        os << "Result(status='" << r.status << "', cost=" << r.cost << ", length_m=" << r.length_m
           << ", cells=" << r.cells.shape(0) << ", expansions=" << r.expansions
           << ", time_s=" << r.time_s << ")";
        return os.str();
      });

  py::class_<PyPlanner>(m, "Planner",
                        R"doc(The D*+ planner (D* Lite over the D*+ cost model) on a copy of a Grid.

Cost model: a free cell costs free_cost (C_f), an unknown one unknown_cost (C_u), plus the risk
of occupied cells within risk_radius cells ("released": C_u / (d^2 + 2) in the (2r+1) box;
"paper": C_u / (d + 1) where d < r); occupied cells are impassable, and with robot_radius M
(metres) so is every cell whose centre lies within M of an occupied cell's (the risk is then
measured from those blocked cells). Moves are 8-connected (2D)
or 26-connected (3D); a move costs |step| * (C(u) + C(v)) / 2.

Incremental use: set_start() (or a new start in plan()) keeps the search, set_goal() (or a new
goal) starts afresh, update_cells() / update_map() change the map and the next plan() repairs
the search around the changes. Every call releases the GIL: planners in different threads run
in parallel; calls to one planner from several threads run one at a time.

Cells are tuples (x, y) or (x, y, z) (column, row, layer: the CLI's order). Bad arguments raise
ValueError (TypeError for a value that is not a sequence or an array) with the CLI's one-line
message; a failed allocation raises MemoryError. Expected outcomes are statuses of the Result.
)doc")
      .def(
          py::init<const Grid&, double, double, std::int64_t, const std::string&, bool, double,
                   bool>(),
          py::arg("grid"), py::arg("free_cost") = 1.0, py::arg("unknown_cost") = 10000.0,
          py::arg("risk_radius") = 2, py::arg("risk_formula") = "released",
          py::arg("crossing_bound") = false, py::arg("robot_radius") = 0.0,
          py::arg("region_bound") = false,
          R"doc(Copies the grid (the planner's one copy: later changes of grid.states do not reach it) and
builds the cost layer. ValueError when 0 < free_cost <= unknown_cost (finite) and
0 <= risk_radius <= 64 do not hold, risk_formula is neither "released" nor "paper", or
robot_radius (metres) is negative, not finite or more than 64 cells of the grid.
crossing_bound: count the unknown cells a path must cross in the heuristic (for goals behind
unknown space; see the README).
region_bound: raise the heuristic by the bound from the map's regions and the doors between them
(default off; for mines; costs are the same).
)doc")
      .def(
          "plan", &PyPlanner::plan, py::arg("start") = py::none(), py::arg("goal") = py::none(),
          py::arg("max_time") = py::none(), py::arg("smooth") = py::none(),
          py::arg("smooth_spacing") = 0.0,
          R"doc(Plans from start to goal (cells; either may be omitted to keep the current one). A new goal
starts a fresh search; a new start or a map update is repaired incrementally. max_time: seconds
after which the plan stops with status "interrupted" (the next plan() resumes it).
smooth: None, "polyline" or "curve": the found path is also smoothed on the same map
(Result.smoothed; see Planner.smooth); smooth_spacing: the curve's sample spacing in metres
(0: one cell).
ValueError for a cell outside the map or of the wrong dimension, or a bad smooth argument.
)doc")
      .def("plan_world", &PyPlanner::plan_world, py::arg("start_m"), py::arg("goal_m"),
           py::arg("max_time") = py::none(), py::arg("smooth") = py::none(),
           py::arg("smooth_spacing") = 0.0,
           R"doc(plan() between the cells containing two world points (metres; (x, y) or (x, y, z)).
A point outside the map grows the map with unknown cells (an unbounded map, as dsp plan
--goal-world does; the grid's shape and origin change and the cells of the Result are the grown
map's). ValueError for a point too far outside for a grid (2^23 cells along an axis).
)doc")
      .def(
          "set_start", [](PyPlanner& p, const py::object& c) { p.set_endpoint(c, true); },
          py::arg("cell"), "Moves the start, keeping the search. ValueError outside the map.")
      .def(
          "set_goal", [](PyPlanner& p, const py::object& c) { p.set_endpoint(c, false); },
          py::arg("cell"),
          "Sets the goal; a different goal resets the search. ValueError outside the map.")
      .def(
          "update_cells", &PyPlanner::update_cells, py::arg("cells"), py::arg("states"),
          R"doc(Changes cell states: cells is an (N, 2) or (N, 3) integer array (rows x, y[, z]; any layout),
states an (N,) integer array of FREE, UNKNOWN or OCCUPIED; a later row of the same cell wins.
Costs and risk are recomputed around the changed cells only; the next plan() repairs the search.
ValueError (and nothing applied) for a cell outside the map, a bad state, dtype or shape.
)doc")
      .def(
          "update_map", &PyPlanner::update_map, py::arg("grid"),
          R"doc(Installs a newer version of the map (same resolution and dimensionality, origin a whole number
of cells away; the bounds may grow or shrink): the planner finds the changed cells and repairs
its search. Start and goal keep their world positions (one outside the new bounds is cleared).
ValueError when the grids do not align.
)doc")
      .def(
          "cost_layer", &PyPlanner::cost_layer,
          R"doc(C(v) of every cell under the current map (free or unknown cost plus risk), a float64 array of
the grid's shape; +inf for occupied cells.

The array is dense whatever the planner holds: the planner keeps a map in blocks, allocated only
where the map is known or within the risk radius of an obstacle, but this array has 8 bytes for
every cell of the bounding box (a 2500 x 2500 x 150 mine: 7.5 GB). On maps that large, read the
costs from the Grid given to the planner instead (the cost of unknown space out of every
obstacle's reach is ``unknown_cost``).
)doc")
      .def(
          "smooth", &PyPlanner::smooth_cells, py::arg("cells"), py::arg("kind") = "polyline",
          py::arg("spacing") = 0.0,
          R"doc(Smooths a path of cells (an (N, 2|3) integer array, start first: a plan's Result.cells, or
the cells of an earlier polyline) on the current map, with dsp's guarantee: no segment's
supercover holds an occupied cell or leaves the grid, and the line integral of C(v) along the
result is never above the input's. kind "polyline" (shortcuts through a subset of the cells'
centres) or "curve" (a centripetal Catmull-Rom spline through the polyline, sampled every
`spacing` metres, 0: one cell, kept straight where a piece fails a check). A path the smoother
refuses (a cell outside the map or occupied, a segment through an obstacle) gives a Smoothed
whose status says why; a bad kind, spacing, dtype or shape raises ValueError.
)doc")
      .def("memory_bytes", &PyPlanner::memory_bytes,
           "Bytes held by the planner: its copy of the grid, the per-cell cost arrays and the "
           "search state.")
      .def_property_readonly(
          "start", [](PyPlanner& p) { return p.endpoint(true); },
          "The current start cell, or None.")
      .def_property_readonly(
          "goal", [](PyPlanner& p) { return p.endpoint(false); }, "The current goal cell, or None.")
      .def_property_readonly("shape", &PyPlanner::shape,
                             "Shape of the planner's current grid, (ny, nx) or (nz, ny, nx).");
}

}  // namespace dsp::python
