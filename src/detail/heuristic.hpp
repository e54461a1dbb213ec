// The heuristic of D* Lite's keys: a lower bound on the cost from the start to a vertex.
//
// Owns: the start (its vertex and padded coordinates), the start region (Escape: exact costs
// near the start and the least extra cost E of leaving them), the crossing bound's use
// (detail/crossing_bound.hpp: built for a goal, dropped when a change weakens it), h itself
// (heuristic_at), and the bookkeeping of how much h can drop anywhere when the start moves or
// costs near it change (sync_start, drop_crossing: what k_m must absorb).
//
// Invariant: h is admissible and consistent for the current costs and start (with the start
// region made for them, or marked dirty); each call that changes h returns by how much h can
// have dropped at any vertex, so that a caller adding it to k_m keeps every key a lower bound.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "detail/cost_layer.hpp"
#include "detail/crossing_bound.hpp"
#include "detail/region_bound.hpp"
#include "dsp/cost_model.hpp"

namespace dsp::detail {

/// The heuristic's start region (see StartHeuristic::heuristic_at): exact costs from the start to
/// the cells a small Dijkstra settled in a box around it, and the least extra cost E of leaving
/// them.
struct Escape {
  bool active = false;                  // false: no table, E = (C(start) - C_f) / 2
  std::int32_t cx = 0, cy = 0, cz = 0;  // padded coordinates of the start it belongs to
  std::int32_t side = 0, layers = 1;    // the box: side x side x layers cells around (cx, cy, cz)
  std::vector<double> dist;             // exact cost from the start, +infinity if not settled
  /// Index in `dist` of box coordinates (lx, ly, lz), each from 0.
  [[nodiscard]] std::size_t index(std::int32_t lx, std::int32_t ly, std::int32_t lz) const {
    return static_cast<std::size_t>(lx + static_cast<std::int64_t>(side) *
                                             (ly + static_cast<std::int64_t>(side) * lz));
  }
  double extra = 0.0;  // E
};

/// The island bound of the heuristic (see StartHeuristic::heuristic_at): the bounding box of the
/// start's island and how far it lies from any other light cell.
struct Island {
  bool active = false;
  Cell lo{}, hi{};     // padded coordinates of the island's bounding box
  double near = 0.0;   // c1: half the longest move
  double reach = 0.0;  // R - c2: the largest psi
  /// How many cells a search from the start would flood before the bound lets it leave: the box
  /// cells within R (Chebyshev) of the island's box; and an upper bound of the light cells of the
  /// map (the cells of the blocks that may hold one). See Planner's choose_shares.
  std::uint64_t ball = 0, light = 0;
};

class StartHeuristic {
 public:
  static constexpr double kInf = CostLayer::kInf;

  // The start region's box and how many cells its Dijkstra settles at most. Measured with
  // dsp_scenarios (BENCHMARKS.md): 512 to 4096 pops gave the same tails; the 3D radius took the
  // Warframe Simple p95 from 537 ms (no region) to 30 ms (10) and 26 ms (12); in 2D the radius
  // made no measurable difference between 2 and 16 on random512.
  static constexpr std::int32_t kEscapeRadius2d = 16;
  static constexpr std::int32_t kEscapeRadius3d = 12;
  static constexpr std::size_t kEscapePops = 1024;

  /// The start: vertex v at padded coordinates (x, y, z). h changes with it; sync_start() says
  /// by how much.
  void set_start(Vertex v, std::int32_t x, std::int32_t y, std::int32_t z) {
    start_v_ = v;
    start_px_ = x;
    start_py_ = y;
    start_pz_ = z;
  }
  [[nodiscard]] Vertex start_v() const { return start_v_; }
  [[nodiscard]] std::int32_t start_x() const { return start_px_; }
  [[nodiscard]] std::int32_t start_y() const { return start_py_; }
  [[nodiscard]] std::int32_t start_z() const { return start_pz_; }

  /// The heuristic h(v): a lower bound on the cost from the start to padded coordinates
  /// (x, y, z). Far from the start it is f(v) = C_f octile(start, v) + E; near a start in a risk
  /// or unknown region it is min(d(v), f(v)) on the cells d is known for; h(start) = 0.
  ///
  /// Why: D* Lite searches from the goal, and every key of it carries the cost of leaving the
  /// start. A start deep in a risk region (every cell near it costs hundreds or thousands) makes
  /// every path dear by a constant that C_f octile does not see, and the search floods everything
  /// cheaper than that constant. So before searching, a small Dijkstra from the start (a box of
  /// radius kEscapeRadius, at most kEscapePops cells) settles a set S of cells with exact costs
  /// d, and E = min over the unsettled neighbours v of S of (tentative d(v) - C_f octile(v)).
  ///  - Admissible: a path to v outside S leaves S by some move u -> w, so it costs at least
  ///    d(u) + c(u, w) + C_f octile(w, v) >= C_f octile(w) + E + C_f octile(w, v) >=
  ///    C_f octile(v) + E, since moves cost at least C_f |step|.
  ///  - Consistent: f and d are each consistent (d is an exact distance, and f moves by at most
  ///    C_f |step| per move), min keeps that, and across the border of S f(w) <= d(u) + c(u, w)
  ///    by the choice of E.
  /// Without the region (a start with cost C_f, or no way out of the box) E is
  /// (C(start) - C_f)/2: every path leaves the start by a move costing
  /// |step| (C(start) + C(next)) / 2 >= |step| C_f + (C(start) - C_f) / 2.
  [[nodiscard]] double heuristic_at(const CostLayer& layer, std::int32_t x, std::int32_t y,
                                    std::int32_t z, bool with_region = true) const {
    const std::int32_t dx = x - start_px_, dy = y - start_py_, dz = z - start_pz_;
    if ((dx | dy | dz) == 0)
      return 0.0;
    const CostParams& params = layer.params();
    const double straight = params.free_cost * octile_distance(dx, dy, dz);
    const double f = straight + escape_.extra;
    double h = f;
    if (escape_.active) {
      // Box coordinates, as unsigned: a coordinate below the box wraps above its side.
      const std::int32_t r = escape_.side / 2;
      const std::int32_t lx = x - escape_.cx + r, ly = y - escape_.cy + r,
                         lz = z - escape_.cz + (escape_.layers / 2);
      const auto side = static_cast<std::uint32_t>(escape_.side);
      if ((static_cast<std::uint32_t>(lx) < side) & (static_cast<std::uint32_t>(ly) < side) &
          (static_cast<std::uint32_t>(lz) < static_cast<std::uint32_t>(escape_.layers))) {
        h = std::min(escape_.dist[escape_.index(lx, ly, lz)], f);
      }
    }
    if (island_.active) {
      const double psi =
          std::min(octile_distance(std::max({0, island_.lo.x - x, x - island_.hi.x}),
                                   std::max({0, island_.lo.y - y, y - island_.hi.y}),
                                   std::max({0, island_.lo.z - z, z - island_.hi.z})) -
                       island_.near,
                   island_.reach);
      if (psi > 0.0)
        h = std::max(h, straight + (params.unknown_cost - params.free_cost) * psi);
    }
    if (with_region && graph_ != nullptr && region_.current(*graph_))
      h = std::max(h, region_.at(layer, x, y, z, layer.code_at(x, y, z)));
    if (crossing_.active()) {
      // max(h, h_U): both are admissible and consistent, so their maximum is (crossing_bound.hpp).
      const auto v = static_cast<Vertex>(x + static_cast<std::int64_t>(layer.px()) *
                                                 (y + static_cast<std::int64_t>(layer.py()) * z));
      const std::uint32_t deficit = crossing_.deficit(crossing_k_, v);
      if (deficit > 0)
        h = std::max(h, straight + crossing_weight(params) * deficit);
    }
    return h;
  }
  /// The island bound, for a start in a small island of light cells (passable, costing less than
  /// C_u) in heavy space: a goal past the frontier, a surveyed waypoint in unknown space, as the
  /// forward search's start region around the planner's goal. Let I be the start's island (the
  /// start and the light cells its legal moves reach through light cells, at most kIslandCells),
  /// B its bounding box, R the least octile distance from B to a light cell outside I, and m the
  /// longest move (sqrt 3 in 3D, sqrt 2 in 2D). Then
  ///     h_I(v) = C_f octile(s, v) + (C_u - C_f) psi(v),
  ///     psi(v) = max(0, min(octile(v, B) - m / 2, R - m)),
  /// and h is max(h, h_I).
  ///  - Admissible: take a path from s to v and its last cell p in I. If every cell after p is
  ///    heavy, the part after p is at least octile(v, B) long, and each of its moves costs
  ///    |step| C_u except the first, which costs at least |step| (C_f + C_u) / 2: its cost is at
  ///    least C_f |part| + (C_u - C_f) (octile(v, B) - m / 2). Else it reaches a light cell q
  ///    outside I through heavy cells (a legal move from I to a light cell puts that cell in I),
  ///    at least R away, the first and last moves costing half the extra: C_f |part| +
  ///    (C_u - C_f) (R - m). Moves cost at least C_f |step| elsewhere, and the parts add up to at
  ///    least octile(s, v).
  ///  - Consistent: octile(v, B) changes by at most |step| along a move, and psi can rise from u
  ///    to v by more than (C(u) + C(v) - 2 C_f) |step| / (2 (C_u - C_f)) only if both cells are
  ///    light; but a light cell outside I has psi = R - m, its light neighbours too, and a cell
  ///    of I has psi = 0. (Across a light-heavy move psi changes by at most |step| - m / 2 <=
  ///    |step| / 2.)
  /// Only the forward search uses it (set_island): a fresh search each plan, never synced, whose
  /// start (the planner's goal) is the one most likely to lie in unknown space. Finding R reads
  /// the cost layer's blocks (CostLayer::nearest_light_cell), so it is made only when the island
  /// is small.
  /// The largest island: its search runs at every forward search's start, and a goal in a
  /// large region of light cells (most goals) stops it here.
  static constexpr std::size_t kIslandCells = 256;
  void set_island(bool on) { island_enabled_ = on; }
  [[nodiscard]] const Island& island() const { return island_; }
  [[nodiscard]] Island make_island(const CostLayer& layer) const;

  /// (C_u - C_f) / 2: the least extra cost of a half unit of the crossing bound.
  [[nodiscard]] static double crossing_weight(const CostParams& params) {
    return 0.5 * (params.unknown_cost - params.free_cost);
  }

  // ---- the region bound ----
  /// The region graph of the cost layer (region_bound.hpp), or none; h is then max(h, h_R) with
  /// h_R the region bound from the start, solved by restart() and sync_start(). A planner sets it
  /// before every use (a copied planner's searches point at the copy's graph).
  void set_graph(RegionGraph* graph) {
    graph_ = graph;
    region_.rebind(graph);
  }
  [[nodiscard]] const RegionBound& region_bound() const { return region_; }
  /// Lazy like the start region (set_lazy_escape): restart() marks the bound pending and a
  /// fresh search calls build_pending_region() at every step once it has expanded
  /// escape_trigger() vertices (raising h keeps every queued key a lower bound, and h(start) = 0
  /// stays), so that the plans that end within a few dozen expansions do not pay for it.
  [[nodiscard]] bool region_pending() const { return region_pending_; }
  /// Whether the region bound proves that no path joins the start and vertex v.
  [[nodiscard]] bool goal_unreachable(const CostLayer& layer, Vertex v) const {
    if (graph_ == nullptr || !region_.current(*graph_))
      return false;
    std::int32_t x, y, z;
    layer.decode(v, x, y, z);
    return region_.uncapped(layer, x, y, z, layer.code_at(x, y, z)) == kInf;
  }
  /// The graph went stale: the bound goes now (a repair that follows may not sync first);
  /// returns by how much h can have dropped anywhere (its largest value).
  [[nodiscard]] double drop_region() {
    const double drop = region_.active() ? region_.max_value() : 0.0;
    region_.clear();
    region_pending_ = graph_ != nullptr;
    return drop;
  }

  /// Makes the region graph when stale and solves the bound, once the search has done work in
  /// proportion to theirs: each call is a step of this (backward) search, and the graph is made
  /// after kRegionFactor times its estimated work (RegionGraph::build_work, in expansions) less
  /// kRegionAllowance, the bound solved after as many steps again for its Dijkstra's
  /// (solve_work); a graph already made waits for the Dijkstra's share alone. A quarter: once
  /// the forward search races it (after RaceOptions::first_alone_expansions), the backward
  /// search gets a quarter of a first plan's work, so the plan as a whole has done about the
  /// work the graph will cost before it pays for it (the first plans on freiburg1_360.bt paid
  /// 0.7 s of graph for 193 expansions, and every later plan there 50 ms of Dijkstra). A graph
  /// or a Dijkstra estimated at most kRegionAllowance expansions (about a millisecond) is made at
  /// once, as before. Raising h there keeps the invariant: only fresh searches call this.
  void build_pending_region(const CostLayer& layer) {
    if (region_wait_ > 0) {
      --region_wait_;
      return;
    }
    make_pending_region(layer);
  }
  /// See build_pending_region; the factor chosen with the 0.2 m mines and dsp_latency
  /// (docs/design/search.md, "The region bound").
  static constexpr double kRegionFactor = 0.25;
  static constexpr std::uint64_t kRegionAllowance = 2048;
  /// The steps build_pending_region waits for work `w` (an estimate, in expansions).
  [[nodiscard]] static std::uint64_t region_wait(std::uint64_t w);
  /// Seconds spent making the region graph since the last call.
  [[nodiscard]] double take_build_seconds() { return std::exchange(build_s_, 0.0); }

  // ---- the start region ----
  /// Forgets the crossing bound and makes the start region anew for the current start and costs:
  /// the heuristic of a fresh search, whose keys are all computed after this.
  void restart(const CostLayer& layer);
  /// The start region for the current start and costs (see heuristic_at); without `region`
  /// only E of the one-move bound, (C(start) - C_f) / 2.
  [[nodiscard]] Escape make_escape(const CostLayer& layer, bool region = true) const;
  /// Lazy start regions: restart() and sync_start() then give only the one-move bound, and the
  /// search builds the region (build_pending_escape) once it has expanded escape_trigger()
  /// vertices. The region's Dijkstra settles up to kEscapePops cells, about as much work as
  /// that many expansions (2.3 M instructions in 3D), which most plans, a few dozen expansions
  /// long, would pay for nothing; building it later only raises h (its exact costs and its E are
  /// at least the one-move bound), which keeps every queued key a lower bound. Measured with
  /// dsp_latency: 512 in both cases cost plans that needed the region about 512 expansions of
  /// flooding first (0.15 ms where the A* took 0.01 ms on arena.map, 1 ms against 0.13 ms on
  /// freiburg1_360.bt).
  void set_lazy_escape(bool lazy) { lazy_ = lazy; }
  [[nodiscard]] static std::uint64_t escape_trigger(const CostLayer& layer) {
    return layer.pad_z() == 0 ? 32 : 128;
  }
  /// A start region is wanted but not built yet (lazy).
  [[nodiscard]] bool escape_pending() const { return escape_pending_; }
  void build_pending_escape(const CostLayer& layer);
  /// By how much h can drop anywhere from `a` to `b`, two start regions of the same start.
  [[nodiscard]] static double max_drop(const CostParams& params, const Escape& a, const Escape& b);
  [[nodiscard]] static std::int32_t escape_radius(const CostLayer& layer) {
    return layer.pad_z() == 0 ? kEscapeRadius2d : kEscapeRadius3d;
  }
  /// Marks the start region stale when a changed cost lies in it (or next to it).
  void note_changes_near_start(const CostLayer& layer, const std::vector<Vertex>& changed);
  /// The same for every cell of a box (padded coordinates), such as cells a grown map opened.
  void note_box_near_start(const CostLayer& layer, const Cell& lo, const Cell& hi) {
    const std::int32_t r = escape_radius(layer) + 1;
    if (start_px_ >= lo.x - r && start_px_ <= hi.x + r && start_py_ >= lo.y - r &&
        start_py_ <= hi.y + r && start_pz_ >= lo.z - r && start_pz_ <= hi.z + r)
      escape_dirty_ = true;
  }
  /// Brings h up to date with the start and the costs near it; returns by how much h can have
  /// dropped at any vertex (what k_m must absorb).
  ///
  /// When the start moved from a to b that is at most C_f octile(a, b) + E(a)
  /// (h_a <= C_f octile(a, s) + E(a) and h_b >= C_f octile(b, s)); when only costs near the start
  /// changed, the largest drop between the two start regions, computed cell by cell.
  [[nodiscard]] double sync_start(const CostLayer& layer);
  [[nodiscard]] const Escape& escape() const { return escape_; }

  // ---- the crossing bound ----
  /// Builds the crossing bound from `goal_v` (when `enabled`; not when its byte per cell would
  /// crowd out a search memory limit). Raising h keeps every queued key a lower bound, so a
  /// search can go on with it at once (stale keys are fixed when they reach the top). Returns the
  /// vertices the bound's search visited.
  /// The largest box the crossing bound is built for (it takes a byte per cell of the box).
  static constexpr std::size_t kMaxCrossingBox = std::size_t{1} << 31;
  std::size_t build_crossing(const CostLayer& layer, Vertex goal_v, bool enabled,
                             std::size_t search_memory_limit);
  /// Switches the crossing bound off (a change made it invalid); returns by how much h can have
  /// dropped anywhere: at most crossing_weight() * K.
  [[nodiscard]] double drop_crossing(const CostParams& params);
  /// A cell lost its block or its weight since the bound was built.
  void note_weakened() { crossing_weakened_ = true; }
  [[nodiscard]] bool crossing_weakened() const { return crossing_weakened_; }
  /// Built (or found useless) since the last change weakened it.
  [[nodiscard]] bool crossing_tried() const { return crossing_tried_; }
  [[nodiscard]] const CrossingBound& crossing() const { return crossing_; }

  /// The box was reallocated: padded coordinates move by t.
  void shift(const Cell& t) {
    start_px_ += t.x;
    start_py_ += t.y;
    start_pz_ += t.z;
    escape_.cx += t.x;  // the start region's table is relative to its centre
    escape_.cy += t.y;
    escape_.cz += t.z;
    last_px_ += t.x;
    last_py_ += t.y;
    last_pz_ += t.z;
    island_.lo = Cell{island_.lo.x + t.x, island_.lo.y + t.y, island_.lo.z + t.z};
    island_.hi = Cell{island_.hi.x + t.x, island_.hi.y + t.y, island_.hi.z + t.z};
  }
  [[nodiscard]] std::size_t memory_bytes() const {
    return crossing_.memory_bytes() + region_.memory_bytes();
  }
  /// Frees the crossing bound and the start region's table (until the next restart()).
  void release() {
    island_ = Island{};
    crossing_.deactivate();
    crossing_k_ = 0;
    escape_ = Escape{};
    escape_pending_ = false;
    region_.clear();
    region_pending_ = false;
  }

 private:
  Vertex start_v_ = 0;
  std::int32_t start_px_ = 0, start_py_ = 0, start_pz_ = 0;  // padded coordinates of the start
  std::int32_t last_px_ = 0, last_py_ = 0, last_pz_ = 0;     // the start at the last k_m update
  Escape escape_;
  bool escape_dirty_ = false;    // costs changed within the start region since `escape_` was made
  bool lazy_ = false;            // see set_lazy_escape
  bool escape_pending_ = false;  // a region is wanted but not built yet
  bool island_enabled_ = false;  // see set_island
  Island island_;
  RegionGraph* graph_ = nullptr;   // see set_graph (built lazily, by build_pending_region)
  RegionBound region_;             // solved for the current start
  bool region_pending_ = false;    // see region_pending
  std::uint64_t region_wait_ = 0;  // steps build_pending_region still waits
  /// build_pending_region's work: the graph (then waits for the solve's share), or the solve.
  void make_pending_region(const CostLayer& layer);
  double build_s_ = 0.0;  // see take_build_seconds
  /// Solves the region bound for the current start; returns by how much h can have dropped
  /// anywhere since the last solve (see region_bound.hpp).
  double solve_region(const CostLayer& layer);
  /// The start costs more than C_f, so a region could raise h.
  [[nodiscard]] bool wants_region(const CostLayer& layer) const;
  /// The heuristic's crossing bound (see heuristic_at and detail/crossing_bound.hpp), built
  /// during a search, for the search's goal.
  CrossingBound crossing_;
  std::uint32_t crossing_k_ = 0;    // K of the current start, in half units
  bool crossing_tried_ = false;     // built (or found useless) since the last change weakened it
  bool crossing_weakened_ = false;  // a cell lost its block or its weight since it was built
};

}  // namespace dsp::detail
