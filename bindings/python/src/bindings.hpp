// The Python module dsp._dsp: shared pieces of its two halves (grid.cpp: Grid and read_map;
// planner.cpp: Planner and Result). Thin adapters over dsp::core and dsp::io: argument checks
// and conversions, no planning logic.
//
// Errors: bad arguments raise ValueError (TypeError for an argument that is not even an array
// or a sequence), unreadable files OSError, failed allocations MemoryError, each with a one-line
// message worded like the CLI's. Expected outcomes of a plan are statuses in the Result.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"

namespace dsp::python {

namespace py = pybind11;

/// dsp.Grid: a C-contiguous uint8 array shaped (ny, nx) or (nz, ny, nx), shared, never copied,
/// and the geometry it is placed with. `states[y, x]` / `states[z, y, x]` is cell (x, y[, z]):
/// the array's memory order is the planner's linear order (GridGeometry::index).
struct Grid {
  py::array states;
  GridGeometry geometry;
};

/// Raises OSError with `message` (pybind11 has no built-in translation for it).
[[noreturn]] void raise_os_error(const std::string& message);
/// Raises MemoryError with `message`.
[[noreturn]] void raise_memory_error(const std::string& message);

/// The planner's own copy of the grid's cells: the one copy of the input grid. Checks that every
/// value is a CellState (ValueError naming the first bad cell and `what`). Needs the GIL.
[[nodiscard]] OccupancyGrid copy_for_planner(const Grid& grid, const char* what);

void bind_grid(py::module_& m);
void bind_planner(py::module_& m);

}  // namespace dsp::python
