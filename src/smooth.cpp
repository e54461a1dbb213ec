// Path smoothing: an exact supercover walk with the line integral of C(v), greedy
// farthest-visible shortcuts, vertex sliding, and a checked centripetal Catmull-Rom curve.
#include "dsp/smooth.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "dsp/planner.hpp"

namespace dsp {

std::string_view to_string(SmoothKind k) {
  switch (k) {
    case SmoothKind::polyline:
      return "polyline";
    case SmoothKind::curve:
      return "curve";
  }
  return "unknown_kind";
}

std::string_view to_string(SmoothStatus s) {
  switch (s) {
    case SmoothStatus::ok:
      return "ok";
    case SmoothStatus::no_map:
      return "no_map";
    case SmoothStatus::invalid_options:
      return "invalid_options";
    case SmoothStatus::invalid_costs:
      return "invalid_costs";
    case SmoothStatus::grid_too_large:
      return "grid_too_large";
    case SmoothStatus::empty_path:
      return "empty_path";
    case SmoothStatus::cell_out_of_map:
      return "cell_out_of_map";
    case SmoothStatus::occupied_cell:
      return "occupied_cell";
    case SmoothStatus::repeated_cell:
      return "repeated_cell";
    case SmoothStatus::blocked_segment:
      return "blocked_segment";
  }
  return "unknown_status";
}

bool SmoothOptions::valid() const {
  return std::isfinite(spacing_m) && spacing_m >= 0.0;
}

namespace {

/// Lattice units per cell: every vertex the smoother traces has integer coordinates in these.
constexpr std::int64_t kUnit = 1024;
/// "Not above" allows this relative rounding (see the header).
constexpr double kCostTolerance = 1e-12;
/// Vertex sliding: candidate positions tried per vertex and pass (shortest first), and passes.
constexpr int kSlideTries = 6;
constexpr int kSlidePasses = 3;
/// Curve samples closer than this (cells) are refused as options (invalid_options).
constexpr double kMinSpacingCells = 1.0 / 64.0;

using Lattice = std::array<std::int64_t, 3>;

Lattice centre(const Cell& c) {
  return {c.x * kUnit + kUnit / 2, c.y * kUnit + kUnit / 2, c.z * kUnit + kUnit / 2};
}

GridPoint to_grid_point(const Lattice& p) {
  constexpr double k = static_cast<double>(kUnit);
  return {static_cast<double>(p[0]) / k, static_cast<double>(p[1]) / k,
          static_cast<double>(p[2]) / k};
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {  // b > 0
  const std::int64_t q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}

double distance(const Lattice& a, const Lattice& b) {
  const double dx = static_cast<double>(b[0] - a[0]);
  const double dy = static_cast<double>(b[1] - a[1]);
  const double dz = static_cast<double>(b[2] - a[2]);
  return std::sqrt(dx * dx + dy * dy + dz * dz) / static_cast<double>(kUnit);
}

bool within_budget(double cost, double budget) {
  return cost <= budget + kCostTolerance * std::abs(budget);
}

/// The outcome of tracing one segment.
struct Trace {
  bool free = true;     ///< no occupied cell and no cell outside the grid in the supercover
  bool within = true;   ///< the line integral is within the budget (false: stopped early)
  double cost = 0.0;    ///< line integral (partial when !free or !within)
  double length = 0.0;  ///< length in cell units
};

/// The exact supercover walk. CostFn(Cell) -> C(v) for a cell inside the grid (+inf: occupied).
template <class CostFn>
class Tracer {
 public:
  Tracer(const GridGeometry& g, CostFn cost) : size_{g.size_x, g.size_y, g.size_z}, cost_(cost) {}

  /// Walks the segment a -> b through every cell whose closed box it meets. Stops as soon as a
  /// cell is occupied or outside the grid (free = false) or the accumulated line integral
  /// exceeds `budget` (within = false).
  Trace trace(const Lattice& a, const Lattice& b, double budget) const {
    Trace out;
    std::array<std::int64_t, 3> lo{};
    std::array<std::int64_t, 3> hi{};
    double cmax = 0.0;
    // Both end points first: afterwards every coordinate lies inside the grid, which bounds
    // the products below by 2^61. An end point inside one cell (off every plane) needs only the
    // range check: the piece of the segment next to it visits that cell.
    out.length = distance(a, b);
    for (const Lattice* e : {&a, &b}) {
      point_box(*e, lo, hi);
      if (!(lo == hi && out.length > 0.0 ? inside(lo) : visit(lo, hi, cmax)))
        return blocked(out);
    }
    std::array<std::int64_t, 3> d{};
    for (int k = 0; k < 3; ++k)
      d[k] = b[k] - a[k];
    if (out.length == 0.0)
      return out;

    // Per moving axis: the cell the open piece is in, the next plane to cross (cell units),
    // the step. Constant axes keep the point box of a (two cells when on a plane).
    std::array<std::int64_t, 3> cell{};
    std::array<std::int64_t, 3> next{};
    std::array<std::int64_t, 3> step{};
    point_box(a, lo, hi);
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0)
        continue;
      const bool on_plane = a[k] % kUnit == 0;
      const std::int64_t f = floor_div(a[k], kUnit);
      if (d[k] > 0) {
        cell[k] = f;
        next[k] = f + 1;
        step[k] = 1;
      } else {
        cell[k] = on_plane ? f - 1 : f;
        next[k] = cell[k];
        step[k] = -1;
      }
    }
    // The moving axes, and for each the distance (lattice units) from a to its next plane
    // along the axis: the crossing parameter is t = num / den.
    std::array<int, 3> axes{};
    int moving = 0;
    std::array<std::int64_t, 3> num{};
    std::array<std::int64_t, 3> den{};
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0)
        continue;
      axes[moving++] = k;
      num[k] = std::abs(next[k] * kUnit - a[k]);
      den[k] = std::abs(d[k]);
    }
    std::array<std::int64_t, 3> plo = lo;  // the open piece's cells: moving axes one cell
    std::array<std::int64_t, 3> phi = hi;
    double t_prev = 0.0;
    for (;;) {
      // The next event: the least crossing parameter over moving axes, or 1.
      std::int64_t best_num = 1;
      std::int64_t best_den = 1;
      for (int i = 0; i < moving; ++i) {
        const int k = axes[i];
        if (num[k] * best_den < best_num * den[k]) {
          best_num = num[k];
          best_den = den[k];
        }
      }
      for (int i = 0; i < moving; ++i)
        plo[axes[i]] = phi[axes[i]] = cell[axes[i]];
      cmax = 0.0;
      if (!visit(plo, phi, cmax))
        return blocked(out);
      const double t = best_num == best_den
                           ? 1.0
                           : static_cast<double>(best_num) / static_cast<double>(best_den);
      out.cost += (t - t_prev) * out.length * cmax;
      if (!within_budget(out.cost, budget)) {
        out.within = false;
        return out;
      }
      if (best_num == best_den)
        return out;  // the end point's box was visited first
      // The event point: crossing axes touch the cells on both sides of their plane.
      std::array<bool, 3> crossing{};
      int crossings = 0;
      for (int i = 0; i < moving; ++i) {
        const int k = axes[i];
        crossing[k] = num[k] * best_den == best_num * den[k];
        crossings += crossing[k] ? 1 : 0;
      }
      // Crossing one plane, the event's cells are those of the pieces before and after it;
      // through an edge or a corner, it touches cells that neither piece is in.
      if (crossings > 1) {
        std::array<std::int64_t, 3> elo = plo;
        std::array<std::int64_t, 3> ehi = phi;
        for (int k = 0; k < 3; ++k) {
          if (crossing[k]) {
            elo[k] = std::min(cell[k], cell[k] + step[k]);
            ehi[k] = std::max(cell[k], cell[k] + step[k]);
          }
        }
        if (!visit(elo, ehi, cmax))
          return blocked(out);
      }
      for (int k = 0; k < 3; ++k) {
        if (crossing[k]) {
          cell[k] += step[k];
          next[k] += step[k];
          num[k] += kUnit;
        }
      }
      t_prev = t;
    }
  }

 private:
  static Trace blocked(Trace t) {
    t.free = false;
    return t;
  }

  /// The cells whose closed box holds lattice point p: per axis one cell, or two on a plane.
  static void point_box(const Lattice& p, std::array<std::int64_t, 3>& lo,
                        std::array<std::int64_t, 3>& hi) {
    for (int k = 0; k < 3; ++k) {
      hi[k] = floor_div(p[k], kUnit);
      lo[k] = (p[k] % kUnit == 0) ? hi[k] - 1 : hi[k];
    }
  }

  [[nodiscard]] bool inside(const std::array<std::int64_t, 3>& c) const {
    return c[0] >= 0 && c[1] >= 0 && c[2] >= 0 && c[0] < size_[0] && c[1] < size_[1] &&
           c[2] < size_[2];
  }

  /// Visits the box [lo, hi] of cells: false when one is outside the grid or occupied;
  /// otherwise raises cmax to the highest C among them.
  bool visit(const std::array<std::int64_t, 3>& lo, const std::array<std::int64_t, 3>& hi,
             double& cmax) const {
    for (int k = 0; k < 3; ++k) {
      if (lo[k] < 0 || hi[k] >= size_[k])
        return false;
    }
    if (lo == hi) {  // one cell: the open pieces of a segment off the planes
      const double c =
          cost_(Cell{static_cast<std::int32_t>(lo[0]), static_cast<std::int32_t>(lo[1]),
                     static_cast<std::int32_t>(lo[2])});
      if (!(c < std::numeric_limits<double>::infinity()))
        return false;
      cmax = std::max(cmax, c);
      return true;
    }
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
          const double c = cost_(Cell{static_cast<std::int32_t>(x), static_cast<std::int32_t>(y),
                                      static_cast<std::int32_t>(z)});
          if (!(c < std::numeric_limits<double>::infinity()))
            return false;
          cmax = std::max(cmax, c);
        }
      }
    }
    return true;
  }

  std::array<std::int64_t, 3> size_;
  CostFn cost_;
};

/// Centripetal Catmull-Rom (Barry-Goldman pyramid) between p1 and p2 at u in [0, 1].
struct CatmullRom {
  std::array<GridPoint, 4> p;
  std::array<double, 4> t{};

  CatmullRom(const GridPoint& p0, const GridPoint& p1, const GridPoint& p2, const GridPoint& p3)
      : p{p0, p1, p2, p3} {
    t[0] = 0.0;
    for (int i = 1; i < 4; ++i) {
      const double dx = p[i].x - p[i - 1].x;
      const double dy = p[i].y - p[i - 1].y;
      const double dz = p[i].z - p[i - 1].z;
      // alpha = 1/2: the knot interval is the square root of the chord.
      t[i] = t[i - 1] + std::sqrt(std::sqrt(dx * dx + dy * dy + dz * dz));
    }
  }

  static GridPoint lerp(const GridPoint& a, const GridPoint& b, double ta, double tb, double s) {
    const double wa = (tb - s) / (tb - ta);
    const double wb = (s - ta) / (tb - ta);
    return {wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z};
  }

  [[nodiscard]] GridPoint at(double u) const {
    const double s = t[1] + (t[2] - t[1]) * u;
    const GridPoint a1 = lerp(p[0], p[1], t[0], t[1], s);
    const GridPoint a2 = lerp(p[1], p[2], t[1], t[2], s);
    const GridPoint a3 = lerp(p[2], p[3], t[2], t[3], s);
    const GridPoint b1 = lerp(a1, a2, t[0], t[2], s);
    const GridPoint b2 = lerp(a2, a3, t[1], t[3], s);
    return lerp(b1, b2, t[1], t[2], s);
  }
};

Lattice to_lattice(const GridPoint& p) {
  constexpr double k = static_cast<double>(kUnit);
  return {std::llround(p.x * k), std::llround(p.y * k), std::llround(p.z * k)};
}

template <class CostFn>
class Smoother {
 public:
  Smoother(const GridGeometry& g, CostFn cost, std::span<const Cell> path,
           const SmoothOptions& options)
      : geometry_(g), tracer_(g, cost), cost_(cost), path_(path), options_(options) {}

  SmoothResult run() {
    SmoothResult r;
    r.kind = options_.kind;
    if (!options_.valid())
      return fail(r, SmoothStatus::invalid_options);
    const double spacing_cells =
        options_.spacing_m == 0.0 ? 1.0 : options_.spacing_m / geometry_.resolution_m;
    if (options_.kind == SmoothKind::curve && !(spacing_cells >= kMinSpacingCells))
      return fail(r, SmoothStatus::invalid_options);
    if (geometry_.size_x > kMaxSmoothSide || geometry_.size_y > kMaxSmoothSide ||
        geometry_.size_z > kMaxSmoothSide)
      return fail(r, SmoothStatus::grid_too_large);
    if (path_.empty())
      return fail(r, SmoothStatus::empty_path);
    for (std::size_t i = 0; i < path_.size(); ++i) {
      if (!geometry_.contains(path_[i]))
        return fail(r, SmoothStatus::cell_out_of_map);
      if (!(cost_(path_[i]) < std::numeric_limits<double>::infinity()))
        return fail(r, SmoothStatus::occupied_cell);
      if (i > 0 && path_[i] == path_[i - 1])
        return fail(r, SmoothStatus::repeated_cell);
    }
    const std::size_t n = path_.size();
    p_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      p_[i] = centre(path_[i]);
    prefix_.assign(n, 0.0);
    for (std::size_t i = 1; i < n; ++i) {
      const Trace t = input_step(path_[i - 1], path_[i]);
      if (!t.free)
        return fail(r, SmoothStatus::blocked_segment);
      prefix_[i] = prefix_[i - 1] + t.cost;
      r.input_length_cells += t.length;
    }
    r.input_cost = prefix_[n - 1];

    std::vector<std::size_t> idx = greedy(n, [](std::size_t i) { return i; });
    if (options_.refine)
      slide(idx);
    // Fixed point: greedy over the polyline's own vertices until nothing more can be dropped
    // (re-smoothing the result therefore returns it unchanged).
    while (options_.refine) {
      std::vector<std::size_t> again = greedy(idx.size(), [&idx](std::size_t i) { return idx[i]; });
      if (again.size() == idx.size())
        break;
      idx = std::move(again);
    }
    r.status = SmoothStatus::ok;
    r.path_index = idx;
    r.improved = idx.size() < n;
    if (options_.kind == SmoothKind::polyline) {
      for (std::size_t k = 0; k < idx.size(); ++k) {
        r.vertices.push_back(to_grid_point(p_[idx[k]]));
        if (k > 0) {
          const Trace t = segment(idx[k - 1], idx[k]);
          r.cost += t.cost;
          r.length_cells += t.length;
        }
      }
    } else {
      curve(idx, spacing_cells, r);
    }
    r.length_m = r.length_cells * geometry_.resolution_m;
    r.points.reserve(r.vertices.size());
    for (const GridPoint& v : r.vertices) {
      r.points.push_back({geometry_.origin_m.x + v.x * geometry_.resolution_m,
                          geometry_.origin_m.y + v.y * geometry_.resolution_m,
                          geometry_.origin_m.z + v.z * geometry_.resolution_m});
    }
    return r;
  }

 private:
  static SmoothResult fail(SmoothResult r, SmoothStatus s) {
    r.status = s;
    return r;
  }

  /// One step of the input. A neighbour step is checked and costed directly: its supercover is
  /// the box it spans, and its line integral |step| (C(u) + C(v)) / 2 (the plan's move cost);
  /// a longer one is traced.
  Trace input_step(const Cell& u, const Cell& v) const {
    const std::int32_t dx = std::abs(v.x - u.x);
    const std::int32_t dy = std::abs(v.y - u.y);
    const std::int32_t dz = std::abs(v.z - u.z);
    if (std::max({dx, dy, dz}) > 1)
      return tracer_.trace(centre(u), centre(v), std::numeric_limits<double>::infinity());
    Trace t;
    for (std::int32_t z = std::min(u.z, v.z); z <= std::max(u.z, v.z); ++z) {
      for (std::int32_t y = std::min(u.y, v.y); y <= std::max(u.y, v.y); ++y) {
        for (std::int32_t x = std::min(u.x, v.x); x <= std::max(u.x, v.x); ++x) {
          if (!(cost_(Cell{x, y, z}) < std::numeric_limits<double>::infinity())) {
            t.free = false;
            return t;
          }
        }
      }
    }
    t.length = std::sqrt(static_cast<double>(dx + dy + dz));  // 1, sqrt 2 or sqrt 3
    t.cost = t.length * (cost_(u) + cost_(v)) / 2.0;
    return t;
  }

  Trace segment(std::size_t i, std::size_t j) const {
    return tracer_.trace(p_[i], p_[j], prefix_[j] - prefix_[i]);
  }
  bool shortcut_ok(std::size_t i, std::size_t j) const {
    const Trace t = segment(i, j);
    return t.free && t.within;
  }

  /// Farthest-visible shortcuts over the candidate vertices cand(0..count-1) (increasing path
  /// indices):
  /// from each anchor a, the shortcut a -> a+2 is tried, then ever farther ones at doubling
  /// distances (a+3, a+5, a+9, ...) until one fails (blocked or over budget); a bisection
  /// between the last that passed and the first that failed then finds the farthest passing
  /// one on that stretch. Only checked shortcuts are taken, so the result is always valid;
  /// O(log span) traces per anchor where a linear scan would need O(span).
  template <class Cand>
  std::vector<std::size_t> greedy(std::size_t count, Cand cand) const {
    std::vector<std::size_t> out{cand(0)};
    const std::size_t last = count - 1;
    std::size_t a = 0;
    while (a < last) {
      std::size_t good = a + 1;  // a neighbour step of the input always passes
      std::size_t bad = last + 1;
      for (std::size_t step = 1; good < last;) {
        const std::size_t b = std::min(a + 1 + step, last);
        if (shortcut_ok(cand(a), cand(b))) {
          good = b;
          step *= 2;
        } else {
          bad = b;
          break;
        }
      }
      while (bad <= last && bad - good > 1) {
        const std::size_t mid = good + (bad - good) / 2;
        if (shortcut_ok(cand(a), cand(mid)))
          good = mid;
        else
          bad = mid;
      }
      out.push_back(cand(good));
      a = good;
    }
    return out;
  }

  /// Moves each interior vertex to the path cell between its neighbours that makes the two
  /// segments shortest while both stay free and within budget (the kSlideTries shortest
  /// candidates are tried); repeats while it gains, at most kSlidePasses times.
  void slide(std::vector<std::size_t>& idx) const {
    std::vector<std::pair<double, std::size_t>> order;
    for (int pass = 0; pass < kSlidePasses; ++pass) {
      bool changed = false;
      for (std::size_t k = 1; k + 1 < idx.size(); ++k) {
        const std::size_t prev = idx[k - 1];
        const std::size_t next = idx[k + 1];
        const double current = distance(p_[prev], p_[idx[k]]) + distance(p_[idx[k]], p_[next]);
        order.clear();
        for (std::size_t q = prev + 1; q < next; ++q) {
          const double len = distance(p_[prev], p_[q]) + distance(p_[q], p_[next]);
          if (len < current - 1e-9)
            order.emplace_back(len, q);
        }
        std::sort(order.begin(), order.end());
        int tries = 0;
        for (const auto& [len, q] : order) {
          if (shortcut_ok(prev, q) && shortcut_ok(q, next)) {
            idx[k] = q;
            changed = true;
            break;
          }
          if (++tries == kSlideTries)
            break;
        }
      }
      if (!changed)
        break;
    }
  }

  /// The curve through the polyline `idx`, piece by piece; a piece that fails a check is
  /// replaced by its straight segment.
  void curve(const std::vector<std::size_t>& idx, double spacing_cells, SmoothResult& r) const {
    const std::size_t m = idx.size();
    std::vector<GridPoint> v(m);
    for (std::size_t k = 0; k < m; ++k)
      v[k] = to_grid_point(p_[idx[k]]);
    r.vertices.push_back(v[0]);
    if (m == 1)
      return;
    auto reflect = [](const GridPoint& o, const GridPoint& q) {
      return GridPoint{2.0 * o.x - q.x, 2.0 * o.y - q.y, 2.0 * o.z - q.z};
    };
    bool curved = false;
    std::vector<Lattice> samples;
    for (std::size_t k = 0; k + 1 < m; ++k) {
      const GridPoint before = k == 0 ? reflect(v[0], v[1]) : v[k - 1];
      const GridPoint after = k + 2 == m ? reflect(v[m - 1], v[m - 2]) : v[k + 2];
      const CatmullRom spline(before, v[k], v[k + 1], after);
      sample(spline, idx[k], idx[k + 1], spacing_cells, samples);
      const double budget = prefix_[idx[k + 1]] - prefix_[idx[k]];
      double cost = 0.0;
      double length = 0.0;
      bool ok = true;
      for (std::size_t s = 1; s < samples.size() && ok; ++s) {
        const Trace t = tracer_.trace(samples[s - 1], samples[s], budget - cost);
        ok = t.free && t.within;
        cost += t.cost;
        length += t.length;
      }
      ok = ok && within_budget(cost, budget);
      if (!ok) {
        const Trace t = segment(idx[k], idx[k + 1]);
        ++r.curve_fallbacks;
        r.cost += t.cost;
        r.length_cells += t.length;
        r.vertices.push_back(v[k + 1]);
        continue;
      }
      r.cost += cost;
      r.length_cells += length;
      for (std::size_t s = 1; s < samples.size(); ++s) {
        const GridPoint g = to_grid_point(samples[s]);
        r.vertices.push_back(g);
        curved = curved || off_chord(v[k], v[k + 1], g);
      }
    }
    r.improved = r.improved || curved;
  }

  /// Samples one curve piece (the spline between input vertices i and j) at equal parameter
  /// steps, refined until no two consecutive samples are farther apart than `spacing` (cells);
  /// samples are rounded to the lattice, the end points are the exact centres.
  void sample(const CatmullRom& spline, std::size_t i, std::size_t j, double spacing,
              std::vector<Lattice>& out) const {
    const double chord = distance(p_[i], p_[j]);
    double steps = std::max(1.0, std::ceil(chord / spacing));
    for (int attempt = 0;; ++attempt) {
      out.clear();
      out.push_back(p_[i]);
      const auto n = static_cast<std::size_t>(steps);
      double widest = 0.0;
      for (std::size_t s = 1; s <= n; ++s) {
        const Lattice q = s == n ? p_[j] : to_lattice(spline.at(static_cast<double>(s) / steps));
        if (q == out.back())
          continue;
        widest = std::max(widest, distance(out.back(), q));
        out.push_back(q);
      }
      // The lattice rounding moves a sample by at most sqrt(3)/2048 cell.
      if (widest <= spacing + 1e-3 || attempt == 4)
        return;
      steps = std::ceil(steps * widest / spacing) + 1.0;
    }
  }

  static bool off_chord(const GridPoint& a, const GridPoint& b, const GridPoint& q) {
    const double ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z;
    const double wx = q.x - a.x, wy = q.y - a.y, wz = q.z - a.z;
    const double cx = uy * wz - uz * wy, cy = uz * wx - ux * wz, cz = ux * wy - uy * wx;
    const double len = std::sqrt(ux * ux + uy * uy + uz * uz);
    return std::sqrt(cx * cx + cy * cy + cz * cz) > 1e-6 * len;
  }

  GridGeometry geometry_;
  Tracer<CostFn> tracer_;
  CostFn cost_;
  std::span<const Cell> path_;
  SmoothOptions options_;
  std::vector<Lattice> p_;      // the input's centres
  std::vector<double> prefix_;  // line integral along the input up to each vertex
};

}  // namespace

SmoothResult smooth(const Planner& planner, std::span<const Cell> path,
                    const SmoothOptions& options) {
  if (!planner.has_map()) {
    SmoothResult r;
    r.kind = options.kind;
    r.status = SmoothStatus::no_map;
    return r;
  }
  auto cost = [&planner](const Cell& c) { return planner.cell_cost(c); };
  return Smoother(planner.grid().geometry(), cost, path, options).run();
}

SmoothResult smooth(const CostView& view, std::span<const Cell> path,
                    const SmoothOptions& options) {
  SmoothResult r;
  r.kind = options.kind;
  if (!view.geometry.valid() || view.costs.size() != view.geometry.cell_count()) {
    r.status = SmoothStatus::invalid_costs;
    return r;
  }
  for (const double c : view.costs) {
    if (!(c >= 0.0)) {  // NaN or negative
      r.status = SmoothStatus::invalid_costs;
      return r;
    }
  }
  const GridGeometry& g = view.geometry;
  auto cost = [&view, &g](const Cell& c) { return view.costs[g.index(c)]; };
  return Smoother(g, cost, path, options).run();
}

}  // namespace dsp
