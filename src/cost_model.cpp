#include "dsp/cost_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "detail/obstacle_distance.hpp"

namespace dsp {

std::string_view to_string(RiskFormula f) {
  switch (f) {
    case RiskFormula::released:
      return "released";
    case RiskFormula::paper:
      return "paper";
  }
  return "unknown_formula";
}

Status CostParams::validate() const {
  const bool costs_ok = std::isfinite(free_cost) && std::isfinite(unknown_cost) &&
                        free_cost > 0.0 && unknown_cost >= free_cost;
  const bool radius_ok = risk_radius_cells >= 0 && risk_radius_cells <= kMaxRiskRadius;
  const bool formula_ok =
      risk_formula == RiskFormula::released || risk_formula == RiskFormula::paper;
  return costs_ok && radius_ok && formula_ok ? Status::ok : Status::invalid_parameters;
}

std::vector<std::int32_t> obstacle_distance_sq(const OccupancyGrid& grid, std::int32_t radius) {
  std::vector<std::int32_t> out(grid.size(), kNoObstacle);
  if (grid.size() == 0)
    return out;
  radius = std::max<std::int32_t>(radius, 0);
  const GridGeometry& geo = grid.geometry();
  const detail::CellBox all{Cell{0, 0, 0}, Cell{geo.size_x - 1, geo.size_y - 1, geo.size_z - 1}};
  std::vector<std::int32_t> scratch;
  detail::for_each_obstacle_distance_sq(
      grid, radius, all, scratch, [&](const Cell& c, std::int32_t d2) { out[geo.index(c)] = d2; });
  return out;
}

double risk_cost(std::int32_t d2, const CostParams& params) {
  if (d2 == kNoObstacle)
    return 0.0;
  const double u = params.unknown_cost;
  switch (params.risk_formula) {
    case RiskFormula::released:
      return u / (static_cast<double>(d2) + 2.0);
    case RiskFormula::paper: {
      const std::int64_t r = params.risk_radius_cells;
      if (static_cast<std::int64_t>(d2) >= r * r)
        return 0.0;  // d < r  <=>  d^2 < r^2
      return u / (std::sqrt(static_cast<double>(d2)) + 1.0);
    }
  }
  return 0.0;
}

double cell_cost(CellState s, std::int32_t d2, const CostParams& params) {
  switch (s) {
    case CellState::free:
      return params.free_cost + risk_cost(d2, params);
    case CellState::unknown:
      return params.unknown_cost + risk_cost(d2, params);
    case CellState::occupied:
      break;
  }
  return std::numeric_limits<double>::infinity();
}

std::vector<double> cell_costs(const OccupancyGrid& grid, const CostParams& params) {
  const std::vector<std::int32_t> d2 = obstacle_distance_sq(grid, params.risk_radius_cells);
  std::vector<double> out(grid.size());
  const std::vector<CellState> cells = grid.dense();
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = cell_cost(cells[i], d2[i], params);
  return out;
}

}  // namespace dsp
