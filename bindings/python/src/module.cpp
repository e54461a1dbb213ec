// The extension module dsp._dsp; the package dsp (bindings/python/dsp) re-exports it.
#include "bindings.hpp"
#include "dsp/status.hpp"

PYBIND11_MODULE(_dsp, m) {
  namespace py = pybind11;
  m.doc() = "D*+ risk-aware path planning on numpy occupancy grids (the C++ core of dsp).";
  m.attr("FREE") = static_cast<int>(dsp::CellState::free);
  m.attr("UNKNOWN") = static_cast<int>(dsp::CellState::unknown);
  m.attr("OCCUPIED") = static_cast<int>(dsp::CellState::occupied);
  py::list statuses;
  for (int s = 0; s <= static_cast<int>(dsp::kLastStatus); ++s)
    statuses.append(py::str(std::string(dsp::to_string(static_cast<dsp::Status>(s)))));
  m.attr("STATUSES") = py::tuple(statuses);
  m.attr("__version__") = DSP_VERSION;
  dsp::python::bind_grid(m);
  dsp::python::bind_planner(m);
}
