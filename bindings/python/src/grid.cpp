// dsp.Grid, dsp.Grid.from_occupancy and dsp.read_map.
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bindings.hpp"
#include "dsp/io/map_reader.hpp"

namespace dsp::python {
namespace {

std::string type_name(py::handle obj) {
  return py::str(py::type::handle_of(obj).attr("__name__"));
}

std::string shape_text(const py::array& a) {
  std::ostringstream os;
  os << '(';
  for (py::ssize_t i = 0; i < a.ndim(); ++i)
    os << (i ? ", " : "") << a.shape(i);
  os << (a.ndim() == 1 ? ",)" : ")");
  return os.str();
}

/// `obj` as a numpy array of 2 or 3 positive dimensions; TypeError / ValueError naming `what`.
py::array require_grid_array(py::handle obj, const std::string& what) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(what + ": expected a numpy array, got " + type_name(obj));
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (a.ndim() != 2 && a.ndim() != 3) {
    throw py::value_error(what +
                          ": expected a 2D array (ny, nx) or a 3D array (nz, ny, nx), got shape " +
                          shape_text(a));
  }
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (a.shape(i) <= 0)
      throw py::value_error(what + ": the array is empty, shape " + shape_text(a));
  }
  return a;
}

/// The geometry of an array shaped (ny, nx) or (nz, ny, nx); ValueError when it is not valid.
GridGeometry geometry_of(const py::array& a, double resolution, const py::object& origin,
                         const std::string& what) {
  GridGeometry g;
  const bool three_d = a.ndim() == 3;
  const auto dim = [&](py::ssize_t i) -> std::int32_t {
    const py::ssize_t n = a.shape(i);
    if (n > INT32_MAX)
      throw py::value_error(what + ": shape " + shape_text(a) + " is too large for a grid");
    return static_cast<std::int32_t>(n);
  };
  g.size_x = dim(a.ndim() - 1);
  g.size_y = dim(a.ndim() - 2);
  g.size_z = three_d ? dim(0) : 1;
  if (!std::isfinite(resolution) || resolution <= 0.0) {
    std::ostringstream os;
    os << "resolution: expected a finite number of metres > 0, got " << resolution;
    throw py::value_error(os.str());
  }
  g.resolution_m = resolution;
  if (!origin.is_none()) {
    const auto values = origin.cast<std::vector<double>>();
    if (values.size() != (three_d ? 3u : 2u)) {
      throw py::value_error(std::string("origin: the grid is ") +
                            (three_d ? "3D, give (x, y, z)" : "2D, give (x, y)") + " in metres");
    }
    for (const double v : values) {
      if (!std::isfinite(v))
        throw py::value_error("origin: the coordinates must be finite numbers of metres");
    }
    g.origin_m = Point{values[0], values[1], three_d ? values[2] : 0.0};
  }
  if (!g.valid()) {
    throw py::value_error(what + ": a grid of " + size_string(g) +
                          " cells has too many cells to index (at most 2^31 - 1)");
  }
  return g;
}

/// First cell whose value is not a CellState, as a ValueError naming it, or nothing.
void check_states(const std::uint8_t* data, const GridGeometry& g, const std::string& what) {
  const std::size_t n = g.cell_count();
  for (std::size_t i = 0; i < n; ++i) {
    if (data[i] > 2) {
      throw py::value_error(what + ": cell " + to_string(g.cell(i), !g.is_2d()) + " holds " +
                            std::to_string(data[i]) +
                            "; cells must be FREE (0), UNKNOWN (1) or OCCUPIED (2)");
    }
  }
}

Grid make_grid(py::object states, double resolution, py::object origin) {
  const std::string what = "states";
  py::array a = require_grid_array(states, what);
  if (a.dtype().kind() != 'u' || a.itemsize() != 1) {
    throw py::value_error(what + ": expected dtype uint8 (FREE 0, UNKNOWN 1, OCCUPIED 2), got " +
                          std::string(py::str(a.dtype())) +
                          " (Grid.from_occupancy converts ROS occupancy values)");
  }
  if (!(a.flags() & py::array::c_style)) {
    throw py::value_error(what +
                          ": the array is not C-contiguous (states[y, x] must be the planner's "
                          "memory order); pass numpy.ascontiguousarray(states)");
  }
  const GridGeometry g = geometry_of(a, resolution, origin, what);
  check_states(static_cast<const std::uint8_t*>(a.data()), g, what);
  return Grid{std::move(a), g};
}

Grid from_occupancy(py::object values, double free_thresh, double occupied_thresh,
                    double resolution, py::object origin) {
  const std::string what = "values";
  py::array a = require_grid_array(values, what);
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u') {
    throw py::value_error(what + ": expected integer occupancy (int8: -1 unknown, 0..100), got " +
                          std::string(py::str(a.dtype())));
  }
  if (!(std::isfinite(free_thresh) && std::isfinite(occupied_thresh) && 0.0 <= free_thresh &&
        free_thresh <= occupied_thresh && occupied_thresh <= 1.0)) {
    std::ostringstream os;
    os << "thresholds: need 0 <= free_thresh <= occupied_thresh <= 1; got free_thresh "
       << free_thresh << ", occupied_thresh " << occupied_thresh;
    throw py::value_error(os.str());
  }
  const GridGeometry g = geometry_of(a, resolution, origin, what);
  // One conversion to int64 (a view when it already is), read in C order.
  auto v = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!v)
    throw py::error_already_set();
  std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim());
  py::array_t<std::uint8_t> out(shape);
  const std::int64_t* in = v.data();
  std::uint8_t* dst = out.mutable_data();
  const std::size_t n = g.cell_count();
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t p = in[i];
    if (p < -1 || p > 100) {
      throw py::value_error(what + ": cell " + to_string(g.cell(i), !g.is_2d()) + " holds " +
                            std::to_string(p) + "; occupancy must be -1 (unknown) or 0..100");
    }
    const double f = static_cast<double>(p) / 100.0;
    dst[i] = static_cast<std::uint8_t>(p < 0                 ? CellState::unknown
                                       : f > occupied_thresh ? CellState::occupied
                                       : f < free_thresh     ? CellState::free
                                                             : CellState::unknown);
  }
  return Grid{std::move(out), g};
}

/// A Grid of `grid`'s cells as a dense array (the grid holds them in blocks: a copy of
/// cell_count() bytes, which the array's base owns).
Grid wrap(const OccupancyGrid& grid) {
  auto owned = std::make_unique<std::vector<CellState>>(grid.dense());
  const GridGeometry g = grid.geometry();
  std::vector<py::ssize_t> shape;
  if (!g.is_2d())
    shape.push_back(g.size_z);
  shape.push_back(g.size_y);
  shape.push_back(g.size_x);
  auto* data = reinterpret_cast<std::uint8_t*>(owned->data());
  py::capsule base(owned.get(), [](void* p) { delete static_cast<std::vector<CellState>*>(p); });
  owned.release();
  return Grid{py::array_t<std::uint8_t>(shape, data, base), g};
}

Grid read_map(py::object path, std::uint64_t max_grid_bytes) {
  const std::string file = py::str(py::module_::import("os").attr("fspath")(path));
  io::ReadOptions options;
  options.max_grid_bytes = max_grid_bytes;
  std::optional<io::Result<OccupancyGrid>> read;
  {
    py::gil_scoped_release release;
    read.emplace(io::read_map(file, options));
  }
  if (!*read) {
    const std::string& message = read->error();
    // The readers' one error for a file they could not open (missing, a directory, no
    // permission); anything else is a problem with the content.
    if (message.find(": cannot open file: ") != std::string::npos)
      raise_os_error(message);
    throw py::value_error(message);
  }
  return wrap(read->value());
}

py::tuple origin_of(const GridGeometry& g) {
  if (g.is_2d())
    return py::make_tuple(g.origin_m.x, g.origin_m.y);
  return py::make_tuple(g.origin_m.x, g.origin_m.y, g.origin_m.z);
}

}  // namespace

void raise_os_error(const std::string& message) {
  PyErr_SetString(PyExc_OSError, message.c_str());
  throw py::error_already_set();
}

void raise_memory_error(const std::string& message) {
  PyErr_SetString(PyExc_MemoryError, message.c_str());
  throw py::error_already_set();
}

OccupancyGrid copy_for_planner(const Grid& grid, const char* what) {
  const auto* data = static_cast<const std::uint8_t*>(grid.states.data());
  // The grid shares its array with Python, which may have changed it since: check again.
  check_states(data, grid.geometry, what);
  return OccupancyGrid(grid.geometry,
                       std::vector<CellState>(
                           reinterpret_cast<const CellState*>(data),
                           reinterpret_cast<const CellState*>(data) + grid.geometry.cell_count()));
}

void bind_grid(py::module_& m) {
  py::class_<Grid>(
      m, "Grid", R"doc(An occupancy grid: one state per cell, FREE (0), UNKNOWN (1) or OCCUPIED (2).

``states`` is a C-contiguous uint8 numpy array shaped ``(ny, nx)`` (2D) or ``(nz, ny, nx)``
(3D), so that ``states[y, x]`` (``states[z, y, x]``) is cell ``(x, y)`` (``(x, y, z)``): the
planner's own memory order. The grid shares the array, it does not copy it; a Planner copies it
once when it is built (its own copy, which later changes of the array do not affect).
Cell ``(i, j, k)`` covers the box ``origin + (i, j, k) * resolution`` to
``origin + (i + 1, j + 1, k + 1) * resolution``, in metres; its centre is its world position.

Raises TypeError when ``states`` is not a numpy array, ValueError for another dtype than uint8,
another number of dimensions than 2 or 3, an empty or non-C-contiguous array, a value other than
0, 1 or 2, a resolution that is not a finite number > 0, or an origin that is not 2 (2D) or
3 (3D) finite numbers.
)doc")
      .def(py::init(&make_grid), py::arg("states"), py::arg("resolution") = 1.0,
           py::arg("origin") = py::none(),
           "Wraps ``states`` (uint8, C order) without copying it; ``origin`` defaults to zeros.")
      .def_static(
          "from_occupancy", &from_occupancy, py::arg("values"), py::arg("free_thresh") = 0.196,
          py::arg("occupied_thresh") = 0.65, py::arg("resolution") = 1.0,
          py::arg("origin") = py::none(),
          R"doc(A grid from ROS-style occupancy values (nav_msgs/OccupancyGrid's ``data`` reshaped to
``(height, width)``, so that ``values[y, x]`` is cell ``(x, y)``): -1 is unknown; a value v in
0..100 is occupied when v / 100 > occupied_thresh, free when v / 100 < free_thresh, unknown
otherwise (map_server's trinary rule). Any integer dtype and memory layout; the states are a new
array. ValueError for a value outside -1..100 or thresholds outside
0 <= free_thresh <= occupied_thresh <= 1.
)doc")
      .def_property_readonly(
          "states", [](const Grid& g) { return g.states; },
          "The cell states: the grid's own array (a view, not a copy; writing to it changes the "
          "grid, not the planners already built from it).")
      .def_property_readonly(
          "shape", [](const Grid& g) { return py::tuple(g.states.attr("shape")); },
          "``(ny, nx)`` or ``(nz, ny, nx)``.")
      .def_property_readonly(
          "resolution", [](const Grid& g) { return g.geometry.resolution_m; },
          "Edge length of a cell, metres.")
      .def_property_readonly(
          "origin", [](const Grid& g) { return origin_of(g.geometry); },
          "World position of the minimum corner of cell (0, 0[, 0]), metres: ``(x, y)`` or "
          "``(x, y, z)``.")
      .def_property_readonly(
          "is_3d", [](const Grid& g) { return !g.geometry.is_2d(); },
          "True for a grid shaped (nz, ny, nx).")
      .def("__repr__", [](const Grid& g) {
        std::ostringstream os;
        os << "Grid(shape=" << std::string(py::str(g.states.attr("shape")))
           << ", resolution=" << g.geometry.resolution_m
           << ", origin=" << std::string(py::str(origin_of(g.geometry))) << ")";
        return os.str();
      });

  m.def(
      "read_map", &read_map, py::arg("path"),
      py::arg("max_grid_bytes") = io::ReadOptions{}.max_grid_bytes,
      R"doc(Reads a map file, choosing the reader by extension as ``dsp plan --map`` does: ``.map`` (Moving
AI 2D), ``.3dmap`` (Warframe 3D), ``.yaml``/``.yml`` (ROS map_server and its image), ``.bt``/
``.ot`` (OctoMap). Returns a Grid over the reader's own cells (no copy). A map declaring more
than ``max_grid_bytes`` cells is refused before anything is allocated.

Raises OSError when the file cannot be opened (missing, a directory, unreadable) and ValueError
when its content is bad, with the CLI's one-line message (the file, the line, what is wrong).
)doc");
}

}  // namespace dsp::python
