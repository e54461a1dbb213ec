// A textbook A* on the D*+ cost model, as the yardstick for the planner's first plans: forward
// from the start, a binary heap (std::priority_queue) with lazy deletion, g values in a dense
// array, the same cell costs (dsp::cell_costs), moves, box rule and heuristic (C_f x octile) as
// the contract in cost_model.hpp. Written for the benchmarks; nothing in the library uses it.
//
// Between searches only the cells the previous search touched (those it gave a finite g) are
// reset, not the whole grid: a textbook A* pays per query for what it visits, and a std::fill of
// g and closed over every cell (33 M cells on freiburg1_360.bt, about 300 MB) at each search()
// charged it an O(map) cost that dwarfed short queries and made the yardstick unfair to it in
// query-by-query timings (dsp_latency). The search itself is unchanged.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/grid.hpp"

namespace dsp::bench {

struct AStarResult {
  bool found = false;
  double cost = 0.0;
  std::uint64_t expansions = 0;
};

class TextbookAStar {
 public:
  /// Precomputes C(v) for every cell (the cost layer; not part of a search's time).
  TextbookAStar(const OccupancyGrid& grid, const CostParams& params)
      : geo_(grid.geometry()), params_(params), cost_(cell_costs(grid, params)) {
    const std::int32_t zr = geo_.is_2d() ? 0 : 1;
    for (std::int32_t dz = -zr; dz <= zr; ++dz)
      for (std::int32_t dy = -1; dy <= 1; ++dy)
        for (std::int32_t dx = -1; dx <= 1; ++dx)
          if (dx != 0 || dy != 0 || dz != 0)
            moves_.push_back(
                {dx, dy, dz, std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz))});
    g_.assign(cost_.size(), kInf);
    closed_.assign(cost_.size(), 0);
  }

  AStarResult search(const Cell& start, const Cell& goal) {
    AStarResult out;
    reset_touched();
    const std::size_t s = geo_.index(start), t = geo_.index(goal);
    if (cost_[s] == kInf || cost_[t] == kInf)
      return out;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
    g_[s] = 0.0;
    touched_.push_back(s);
    open.push({h(start, goal), 0.0, s});
    while (!open.empty()) {
      const Entry e = open.top();
      open.pop();
      if (closed_[e.v] || e.g > g_[e.v])
        continue;  // a stale entry (lazy deletion)
      closed_[e.v] = 1;
      ++out.expansions;
      if (e.v == t) {
        out.found = true;
        out.cost = e.g;
        return out;
      }
      const Cell u = geo_.cell(e.v);
      for (const Move& m : moves_) {
        const Cell v{u.x + m.dx, u.y + m.dy, u.z + m.dz};
        if (!geo_.contains(v) || !legal(u, m))
          continue;
        const std::size_t vi = geo_.index(v);
        const double ng = e.g + m.step * (cost_[e.v] + cost_[vi]) * 0.5;
        if (ng < g_[vi]) {
          if (g_[vi] == kInf)
            touched_.push_back(vi);
          g_[vi] = ng;
          open.push({ng + h(v, goal), ng, vi});
        }
      }
    }
    return out;
  }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  struct Move {
    std::int32_t dx, dy, dz;
    double step;
  };
  struct Entry {
    double f, g;
    std::size_t v;
    friend bool operator>(const Entry& a, const Entry& b) {
      return a.f > b.f || (a.f == b.f && a.g < b.g);
    }
  };

  /// Restores g = infinity and closed = 0 on the cells of the previous search: every cell with a
  /// finite g is in touched_ once, and only such cells are ever closed.
  void reset_touched() {
    for (const std::size_t i : touched_) {
      g_[i] = kInf;
      closed_[i] = 0;
    }
    touched_.clear();
  }

  [[nodiscard]] double h(const Cell& a, const Cell& b) const {
    return params_.free_cost * octile_distance(a.x - b.x, a.y - b.y, a.z - b.z);
  }
  /// The box rule: no cell of the box spanned by the move (but u) is occupied or outside.
  [[nodiscard]] bool legal(const Cell& u, const Move& m) const {
    for (const std::int32_t az : {0, m.dz})
      for (const std::int32_t ay : {0, m.dy})
        for (const std::int32_t ax : {0, m.dx}) {
          if (ax == 0 && ay == 0 && az == 0)
            continue;
          const Cell c{u.x + ax, u.y + ay, u.z + az};
          if (!geo_.contains(c) || cost_[geo_.index(c)] == kInf)
            return false;
        }
    return true;
  }

  GridGeometry geo_;
  CostParams params_;
  std::vector<double> cost_;
  std::vector<Move> moves_;
  std::vector<double> g_;
  std::vector<std::uint8_t> closed_;
  std::vector<std::size_t> touched_;  ///< cells given a finite g by the last search
};

}  // namespace dsp::bench
