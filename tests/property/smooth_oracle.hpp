// An independent supercover and line integral for the smoother's tests, written from the
// definitions of the smoother's contract (not from src/smooth.cpp's walk):
//  - supercover: every cell whose closed box the segment meets: a slab test of each candidate
//    cell's closed box in exact rational arithmetic;
//  - line integral: the segment cut at every plane it crosses (all breakpoints sorted exactly);
//    each piece costs its length x the highest C among the cells whose closed box holds it.
// Coordinates are the smoother's continuous cell units, scaled by 2^20 to exact integers (the
// smoother's vertices lie on a 1/1024 lattice; a point that is not on the 2^-20 lattice fails
// the test that converts it).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "dsp/geometry.hpp"
#include "dsp/smooth.hpp"

namespace dsp::test {

__extension__ using Int128 = __int128;  // exact products of 64-bit coordinates
inline constexpr std::int64_t kOracleScale = std::int64_t{1} << 20;

using ScaledPoint = std::array<std::int64_t, 3>;

/// The point scaled by 2^20; false when it is not exactly on that lattice.
inline bool to_scaled(const GridPoint& p, ScaledPoint& out) {
  const std::array<double, 3> v{p.x, p.y, p.z};
  for (int k = 0; k < 3; ++k) {
    const double s = v[k] * static_cast<double>(kOracleScale);
    if (!(std::abs(s) < 9e15) || s != std::floor(s))
      return false;
    out[k] = static_cast<std::int64_t>(s);
  }
  return true;
}

/// A fraction n / d with d > 0.
struct Frac {
  Int128 n;
  Int128 d;
};
inline bool operator<(const Frac& a, const Frac& b) {
  return a.n * b.d < b.n * a.d;
}
inline bool operator<=(const Frac& a, const Frac& b) {
  return a.n * b.d <= b.n * a.d;
}
inline bool operator==(const Frac& a, const Frac& b) {
  return a.n * b.d == b.n * a.d;
}
inline Frac make_frac(Int128 n, Int128 d) {
  return d < 0 ? Frac{-n, -d} : Frac{n, d};
}

inline std::int64_t floor_div_scaled(std::int64_t a) {
  return a >= 0 ? a / kOracleScale : -((-a + kOracleScale - 1) / kOracleScale);
}

/// Does segment a-b meet the closed box of cell c?
inline bool meets_closed_box(const ScaledPoint& a, const ScaledPoint& b,
                             const std::array<std::int64_t, 3>& c) {
  Frac lower{0, 1};
  Frac upper{1, 1};
  for (int k = 0; k < 3; ++k) {
    const Int128 lo = Int128{c[k]} * kOracleScale;
    const Int128 hi = lo + kOracleScale;
    const Int128 d = Int128{b[k]} - a[k];
    if (d == 0) {
      if (a[k] < lo || a[k] > hi)
        return false;
      continue;
    }
    Frac t1 = make_frac(lo - a[k], d);
    Frac t2 = make_frac(hi - a[k], d);
    if (t2 < t1)
      std::swap(t1, t2);
    if (lower < t1)
      lower = t1;
    if (t2 < upper)
      upper = t2;
  }
  return lower <= upper;
}

/// Candidate cells: the segment's bounding box grown by one cell on each side.
inline std::vector<std::array<std::int64_t, 3>> candidate_cells(const ScaledPoint& a,
                                                                const ScaledPoint& b) {
  std::array<std::int64_t, 3> lo{};
  std::array<std::int64_t, 3> hi{};
  for (int k = 0; k < 3; ++k) {
    lo[k] = floor_div_scaled(std::min(a[k], b[k])) - 1;
    hi[k] = floor_div_scaled(std::max(a[k], b[k])) + 1;
  }
  std::vector<std::array<std::int64_t, 3>> out;
  for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
    for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
      for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
        out.push_back({x, y, z});
  return out;
}

/// The supercover of a-b.
inline std::vector<std::array<std::int64_t, 3>> oracle_supercover(const ScaledPoint& a,
                                                                  const ScaledPoint& b) {
  std::vector<std::array<std::int64_t, 3>> out;
  for (const auto& c : candidate_cells(a, b)) {
    if (meets_closed_box(a, b, c))
      out.push_back(c);
  }
  return out;
}

/// Cost of a cell of the supercover: +inf outside the grid.
template <class CostFn>
double oracle_cell_cost(const GridGeometry& g, const CostFn& cost,
                        const std::array<std::int64_t, 3>& c) {
  if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] >= g.size_x || c[1] >= g.size_y || c[2] >= g.size_z)
    return std::numeric_limits<double>::infinity();
  return cost(Cell{static_cast<std::int32_t>(c[0]), static_cast<std::int32_t>(c[1]),
                   static_cast<std::int32_t>(c[2])});
}

/// The line integral of C along a-b; +inf when the supercover holds an occupied cell or a cell
/// outside the grid.
template <class CostFn>
double oracle_line_integral(const GridGeometry& g, const CostFn& cost, const ScaledPoint& a,
                            const ScaledPoint& b) {
  const auto cover = oracle_supercover(a, b);
  for (const auto& c : cover) {
    if (!(oracle_cell_cost(g, cost, c) < std::numeric_limits<double>::infinity()))
      return std::numeric_limits<double>::infinity();
  }
  std::array<Int128, 3> d{};
  double len2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    d[k] = Int128{b[k]} - a[k];
    const double dk = static_cast<double>(b[k] - a[k]) / static_cast<double>(kOracleScale);
    len2 += dk * dk;
  }
  const double length = std::sqrt(len2);
  if (length == 0.0)
    return 0.0;
  std::vector<Frac> ts{{0, 1}, {1, 1}};
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0)
      continue;
    const std::int64_t from = floor_div_scaled(std::min(a[k], b[k]));
    const std::int64_t to = floor_div_scaled(std::max(a[k], b[k])) + 1;
    for (std::int64_t p = from; p <= to; ++p) {
      const Frac t = make_frac(Int128{p} * kOracleScale - a[k], d[k]);
      if (Frac{0, 1} < t && t < Frac{1, 1})
        ts.push_back(t);
    }
  }
  std::sort(ts.begin(), ts.end());
  ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
  double total = 0.0;
  for (std::size_t i = 0; i + 1 < ts.size(); ++i) {
    // Midpoint coordinate k: a_k + d_k (n1 d2 + n2 d1) / (2 d1 d2), compared with each box.
    const Int128 den = 2 * ts[i].d * ts[i + 1].d;
    const Int128 num = ts[i].n * ts[i + 1].d + ts[i + 1].n * ts[i].d;
    double cmax = 0.0;
    for (const auto& c : cover) {
      bool holds = true;
      for (int k = 0; k < 3 && holds; ++k) {
        const Int128 m = Int128{a[k]} * den + d[k] * num;  // midpoint x den
        const Int128 lo = Int128{c[k]} * kOracleScale * den;
        const Int128 hi = lo + Int128{kOracleScale} * den;
        holds = lo <= m && m <= hi;
      }
      if (holds)
        cmax = std::max(cmax, oracle_cell_cost(g, cost, c));
    }
    const double t1 = static_cast<double>(ts[i].n) / static_cast<double>(ts[i].d);
    const double t2 = static_cast<double>(ts[i + 1].n) / static_cast<double>(ts[i + 1].d);
    total += (t2 - t1) * length * cmax;
  }
  return total;
}

/// Checks a smoothed path against the oracle: every segment's supercover free and inside the
/// grid, the summed line integral equal to the reported cost (relative 1e-9) and not above
/// `grid_cost` (relative 1e-9). Returns the oracle's total through `total`.
template <class CostFn>
::testing::AssertionResult oracle_check(const GridGeometry& g, const CostFn& cost,
                                        const SmoothResult& r, double grid_cost,
                                        double* total_out = nullptr) {
  double total = 0.0;
  for (std::size_t i = 1; i < r.vertices.size(); ++i) {
    ScaledPoint a{};
    ScaledPoint b{};
    if (!to_scaled(r.vertices[i - 1], a) || !to_scaled(r.vertices[i], b))
      return ::testing::AssertionFailure() << "vertex " << i << " off the 2^-20 lattice";
    const double c = oracle_line_integral(g, cost, a, b);
    if (!(c < std::numeric_limits<double>::infinity())) {
      return ::testing::AssertionFailure()
             << "segment " << i - 1 << "-" << i << " (" << r.vertices[i - 1].x << ","
             << r.vertices[i - 1].y << "," << r.vertices[i - 1].z << ") -> (" << r.vertices[i].x
             << "," << r.vertices[i].y << "," << r.vertices[i].z
             << ") meets an occupied cell or leaves the grid";
    }
    total += c;
  }
  if (total_out != nullptr)
    *total_out = total;
  const double tol = 1e-9 * std::max(1.0, std::abs(grid_cost));
  if (total > grid_cost + tol)
    return ::testing::AssertionFailure()
           << "line integral " << total << " above grid cost " << grid_cost;
  if (std::abs(total - r.cost) > 1e-9 * std::max(1.0, std::abs(total)))
    return ::testing::AssertionFailure() << "reported cost " << r.cost << " but oracle " << total;
  return ::testing::AssertionSuccess();
}

}  // namespace dsp::test
