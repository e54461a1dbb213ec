// D* Lite (Koenig & Likhachev 2002, the optimized version of Fig. 4) on the D*+ cost model.
//
// Layout: the grid is a window in a padded box (the capacity), with at least one cell of padding
// on each side (x and y; z too in 3D), so that neighbours are found by adding a constant offset
// to a 32-bit vertex index, with no bounds checks: the padding has cost +infinity, which makes
// every move into or across it illegal.
//
// Memory: per cell of the box the planner keeps a 16-bit cost code (C(v) is a function of the
// cell's state and its squared distance to the nearest obstacle, a small set of values looked up
// in a table), plus the 1-byte state of the grid copy and an eighth of a byte of page table.
// The search state exists only for the vertices a search touched, 8 bytes each, in pages of 64:
// g for a consistent vertex, its queue position for a queued one, whose g and rhs are in its queue
// entry (detail/search_state.hpp). Nothing is allocated per edge.
//
// Map growth: when update_map() brings larger or shifted bounds, the window moves inside the box
// if it fits; otherwise the box is reallocated with slack on the sides that grew (a quarter of
// the new size along that axis, at least 8 cells), so that a map growing step by step is copied
// O(log) times, like a std::vector, and each step costs time in proportion to its new cells.
//
// The graph is undirected (c(u, v) == c(v, u), bit for bit), so Pred(u) == Succ(u).
#include "dsp/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <new>
#include <utility>

#include "detail/crossing_bound.hpp"
#include "detail/obstacle_distance.hpp"
#include "detail/search_state.hpp"

namespace dsp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// One of the 8 (2D) or 26 (3D) moves, in padded linear offsets.
struct Move {
  std::int32_t dx = 0, dy = 0, dz = 0;
  std::ptrdiff_t offset = 0;  ///< from u to v
  double step = 1.0;          ///< |step| in cell units
  int hood = 0;               ///< index of v in u's neighbourhood (see Hood)
  std::uint32_t mask = 0;     ///< neighbourhood bits of v and of the other cells of the box
};

/// The costs of the 3x3 (2D) or 3x3x3 (3D) cells around a vertex, loaded once per expansion:
/// every move's legality is then one mask test, since a move's box lies in this neighbourhood.
struct Hood {
  double c[27];
  std::uint32_t blocked;  ///< bit k set when cell k has cost +infinity
};

/// A CellState holds one of its three values (bindings or casts could store any byte).
bool valid_state(CellState s) {
  return static_cast<std::uint8_t>(s) <= static_cast<std::uint8_t>(CellState::occupied);
}

bool all_states_valid(const OccupancyGrid& grid) {
  const std::vector<CellState>& cells = grid.cells();
  return std::all_of(cells.begin(), cells.end(), valid_state);
}

}  // namespace

struct Planner::Impl {
  // ---- map and cost layer ----
  bool has_map = false;
  OccupancyGrid grid;
  CostParams params;
  std::int32_t px = 0, py = 0, pz = 0;  // sizes of the padded box
  std::int32_t ox = 1, oy = 1, oz = 0;  // padded coordinates of cell (0, 0, 0)
  std::int32_t pad_z = 0;               // 1 in 3D, 0 in 2D
  std::vector<Move> moves;
  std::vector<std::ptrdiff_t> hood_offsets;  // 9 or 27, cell k = (dx+1) + 3 (dy+1) + 9 (dz+1)
  int hood_centre = 4;
  // C(v) = code_cost[code[v]]. A cell's cost is a function of its state and of its squared
  // obstacle distance d2 (in [1, 3 r^2], or none), so the planner stores a 16-bit code of that
  // pair; pairs with equal costs share a code, so a code changes exactly when the cost does.
  // Code 0 is +infinity: occupied and padding cells.
  std::vector<std::uint16_t> code;
  std::vector<double> code_cost;
  std::vector<std::uint16_t> free_code, unknown_code;  // by d2, the last entry for "none"
  std::vector<std::uint8_t> heavy_code;  // 1 for codes costing at least C_u (see CrossingBound)
  std::vector<std::int32_t> scratch;

  // ---- search state ----
  detail::SearchState search;  // g, rhs and the queue U, for the touched vertices only
  std::optional<Cell> start, goal;
  std::uint32_t start_v = 0, goal_v = 0;
  std::int32_t start_px = 0, start_py = 0, start_pz = 0;  // padded coordinates of the start
  std::int32_t last_px = 0, last_py = 0, last_pz = 0;     // the start at the last k_m update
  /// The heuristic's start region (see heuristic_at): exact costs from the start to the cells a
  /// small Dijkstra settled in a box around it, and the least extra cost E of leaving them.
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
  Escape escape;
  bool escape_dirty = false;  // costs changed within the start region since `escape` was made
  /// The heuristic's crossing bound (see heuristic_at and detail/crossing_bound.hpp), built
  /// during a search that has expanded kCrossingTrigger vertices, for the search's goal.
  detail::CrossingBound crossing;
  std::uint32_t crossing_k = 0;  // K of the current start, in half units
  bool crossing_tried = false;   // built (or found useless) since the last change weakened it
  std::uint64_t crossing_next = kCrossingTrigger;  // expansions of a call at which to build it
  bool use_crossing = false;                       // Planner::set_crossing_bound
  std::uint64_t crossing_trigger = kCrossingTrigger;
  bool crossing_weakened = false;    // a cell lost its block or its weight since it was built
  std::uint64_t run_expansions = 0;  // see compute_shortest_path
  double km = 0.0;
  bool fresh = true;                    // the search must be initialised by the next plan()
  std::size_t search_memory_limit = 0;  // for plan() only; 0: none
  SearchStats stats;

  /// Everything one D* Lite search keeps between expansions, apart from the map: the members
  /// above that swap_run() exchanges with a SearchRun. plan() races a fresh search, held here
  /// between plans so that its pages are reused, against a repair (see plan()).
  struct SearchRun {
    detail::SearchState search;
    std::uint64_t run_expansions = 0;
    double km = 0.0;
    std::int32_t last_px = 0, last_py = 0, last_pz = 0;
    Escape escape;
    bool escape_dirty = false;
    detail::CrossingBound crossing;
    std::uint32_t crossing_k = 0;
    bool crossing_tried = false, crossing_weakened = false;
    std::uint64_t crossing_next = 0;
  };
  SearchRun spare;
  void swap_run(SearchRun& r) {
    using std::swap;
    swap(search, r.search);
    swap(run_expansions, r.run_expansions);
    swap(km, r.km);
    swap(last_px, r.last_px);
    swap(last_py, r.last_py);
    swap(last_pz, r.last_pz);
    swap(escape, r.escape);
    swap(escape_dirty, r.escape_dirty);
    swap(crossing, r.crossing);
    swap(crossing_k, r.crossing_k);
    swap(crossing_tried, r.crossing_tried);
    swap(crossing_weakened, r.crossing_weakened);
    swap(crossing_next, r.crossing_next);
  }

  // ---- indexing ----
  [[nodiscard]] std::uint32_t vertex(const Cell& c) const {
    return static_cast<std::uint32_t>(
        (c.x + ox) +
        static_cast<std::int64_t>(px) * ((c.y + oy) + static_cast<std::int64_t>(py) * (c.z + oz)));
  }
  void decode(std::uint32_t v, std::int32_t& x, std::int32_t& y, std::int32_t& z) const {
    const auto upx = static_cast<std::uint32_t>(px);
    const auto upy = static_cast<std::uint32_t>(py);
    x = static_cast<std::int32_t>(v % upx);
    const std::uint32_t t = v / upx;
    y = static_cast<std::int32_t>(t % upy);
    z = static_cast<std::int32_t>(t / upy);
  }
  [[nodiscard]] Cell cell_of(std::uint32_t v) const {
    std::int32_t x, y, z;
    decode(v, x, y, z);
    return Cell{x - ox, y - oy, z - oz};
  }
  [[nodiscard]] bool interior(std::uint32_t v) const {
    std::int32_t x, y, z;
    decode(v, x, y, z);
    const GridGeometry& g = grid.geometry();
    return x >= ox && y >= oy && z >= oz && x < ox + g.size_x && y < oy + g.size_y &&
           z < oz + g.size_z;
  }

  // ---- cost model ----
  [[nodiscard]] double cost_at(std::uint32_t v) const { return code_cost[code[v]]; }
  [[nodiscard]] std::uint16_t code_for(CellState s, std::int32_t d2) const {
    if (s == CellState::occupied)
      return 0;
    const std::size_t i = d2 == kNoObstacle ? free_code.size() - 1 : static_cast<std::size_t>(d2);
    return s == CellState::free ? free_code[i] : unknown_code[i];
  }
  /// The code tables of the current parameters.
  void make_codes() {
    const std::int32_t r = params.risk_radius_cells;
    const std::size_t entries = static_cast<std::size_t>(3 * r * r) + 2;  // d2 in [0, 3 r^2], none
    static_assert(1 + 2 * (3 * CostParams::kMaxRiskRadius * CostParams::kMaxRiskRadius + 2) <=
                  std::numeric_limits<std::uint16_t>::max());
    code_cost.assign(1, kInf);
    std::map<double, std::uint16_t> by_cost;
    const auto code_of = [&](CellState s, std::int32_t d2) -> std::uint16_t {
      const double c = dsp::cell_cost(s, d2, params);
      if (c == kInf)
        return 0;
      const auto [it, added] = by_cost.emplace(c, static_cast<std::uint16_t>(code_cost.size()));
      if (added)
        code_cost.push_back(c);
      return it->second;
    };
    free_code.resize(entries);
    unknown_code.resize(entries);
    for (std::size_t i = 0; i < entries; ++i) {
      const std::int32_t d2 = i + 1 == entries ? kNoObstacle : static_cast<std::int32_t>(i);
      free_code[i] = code_of(CellState::free, d2);
      unknown_code[i] = code_of(CellState::unknown, d2);
    }
    heavy_code.assign(code_cost.size(), 0);
    for (std::size_t c = 1; c < code_cost.size(); ++c)
      heavy_code[c] = code_cost[c] >= params.unknown_cost ? 1 : 0;
  }
  void gather(std::uint32_t u, Hood& h) const {
    const std::uint16_t* c = code.data() + u;
    h.blocked = 0;
    for (std::size_t k = 0; k < hood_offsets.size(); ++k) {
      const std::uint16_t ck = c[hood_offsets[k]];
      h.c[k] = code_cost[ck];
      if (ck == 0)
        h.blocked |= 1u << k;
    }
  }
  /// c(u, v) for the move m from the vertex whose neighbourhood is h.
  [[nodiscard]] double edge(const Hood& h, const Move& m) const {
    if (h.blocked & m.mask)
      return kInf;
    return m.step * (h.c[hood_centre] + h.c[m.hood]) * 0.5;
  }
  [[nodiscard]] std::uint32_t neighbour(std::uint32_t u, const Move& m) const {
    return static_cast<std::uint32_t>(static_cast<std::ptrdiff_t>(u) + m.offset);
  }

  // ---- D* Lite ----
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
  [[nodiscard]] double heuristic_at(std::int32_t x, std::int32_t y, std::int32_t z) const {
    if (x == start_px && y == start_py && z == start_pz)
      return 0.0;
    const double f =
        params.free_cost * octile_distance(x - start_px, y - start_py, z - start_pz) + escape.extra;
    double h = f;
    if (escape.active) {
      const std::int32_t r = escape.side / 2;
      const std::int32_t lx = x - escape.cx + r, ly = y - escape.cy + r,
                         lz = z - escape.cz + (escape.layers / 2);
      if (lx >= 0 && ly >= 0 && lz >= 0 && lx < escape.side && ly < escape.side &&
          lz < escape.layers) {
        h = std::min(escape.dist[escape.index(lx, ly, lz)], f);
      }
    }
    if (crossing.active()) {
      // max(h, h_U): both are admissible and consistent, so their maximum is (crossing_bound.hpp).
      const auto v = static_cast<std::uint32_t>(x + static_cast<std::int64_t>(px) *
                                                        (y + static_cast<std::int64_t>(py) * z));
      const std::uint32_t deficit = crossing.deficit(crossing_k, v);
      if (deficit > 0) {
        h = std::max(h,
                     params.free_cost * octile_distance(x - start_px, y - start_py, z - start_pz) +
                         crossing_weight() * deficit);
      }
    }
    return h;
  }
  /// (C_u - C_f) / 2: the least extra cost of a half unit of the crossing bound.
  [[nodiscard]] double crossing_weight() const {
    return 0.5 * (params.unknown_cost - params.free_cost);
  }
  /// A search that has expanded this many vertices in one call builds the crossing bound: below
  /// it the bound's own search would cost more than it can save.
  static constexpr std::uint64_t kCrossingTrigger = 4096;
  /// Builds the crossing bound from the goal (when switched on), `expanded` expansions into a
  /// search. Raising h keeps every queued key a lower bound, so the search goes on with it at
  /// once (stale keys are fixed when they reach the top).
  void build_crossing(std::uint64_t expanded) {
    (void)expanded;
    crossing_weakened = false;
    crossing_tried = true;
    if (!use_crossing || !(params.unknown_cost > params.free_cost))
      return;
    const std::size_t n = box_size();
    if (search_memory_limit != 0 && n > search_memory_limit / 4)
      return;  // its byte per cell would crowd out the search
    const std::size_t budget = n;
    crossing.build(
        n, goal_v, start_v, budget,
        [&](std::uint32_t u, auto&& f) {
          Hood h;
          gather(u, h);
          for (const Move& m : moves) {
            if (!(h.blocked & m.mask))
              f(neighbour(u, m));
          }
        },
        [&](std::uint32_t v) { return heavy_code[code[v]] != 0; });
    stats.crossing_visits += crossing.visits();
    crossing_k = crossing.active() ? crossing.k_for(start_v) : 0;
  }
  /// Switches the crossing bound off (a change made it invalid): h drops by at most
  /// crossing_weight() * K anywhere, which k_m absorbs.
  void drop_crossing() {
    if (crossing.active() && !fresh)
      km += crossing_weight() * crossing_k;
    crossing.deactivate();
    crossing_k = 0;
    crossing_tried = false;
    crossing_weakened = false;
  }
  // The start region's box and how many cells its Dijkstra settles at most. Measured with
  // dsp_scenarios (BENCHMARKS.md): 512 to 4096 pops gave the same tails; the 3D radius took the
  // Warframe Simple p95 from 537 ms (no region) to 30 ms (10) and 26 ms (12); in 2D the radius
  // made no measurable difference between 2 and 16 on random512.
  static constexpr std::int32_t kEscapeRadius2d = 16;
  static constexpr std::int32_t kEscapeRadius3d = 12;
  static constexpr std::size_t kEscapePops = 1024;
  [[nodiscard]] std::int32_t escape_radius() const {
    return pad_z == 0 ? kEscapeRadius2d : kEscapeRadius3d;
  }
  /// The start region for the current start and costs (see heuristic_at).
  [[nodiscard]] Escape make_escape() const {
    Escape e;
    e.cx = start_px;
    e.cy = start_py;
    e.cz = start_pz;
    const double cs = cost_at(start_v);
    e.extra = cs == kInf ? 0.0 : 0.5 * (cs - params.free_cost);
    if (cs == kInf || !(cs > params.free_cost))
      return e;
    const std::int32_t r = escape_radius();
    const std::int32_t rz = pad_z == 0 ? 0 : r;
    e.side = 2 * r + 1;
    e.layers = 2 * rz + 1;
    const std::size_t n = static_cast<std::size_t>(e.side) * static_cast<std::size_t>(e.side) *
                          static_cast<std::size_t>(e.layers);
    std::vector<double> tentative(n, kInf);
    e.dist.assign(n, kInf);
    using Item = std::pair<double, std::uint32_t>;
    std::vector<Item> heap;
    const auto later = [](const Item& a, const Item& b) { return a.first > b.first; };
    const std::size_t centre = e.index(r, r, rz);
    tentative[centre] = 0.0;
    heap.emplace_back(0.0, static_cast<std::uint32_t>(centre));
    std::size_t pops = 0;
    while (!heap.empty() && pops < kEscapePops) {
      std::pop_heap(heap.begin(), heap.end(), later);
      const auto [t, i] = heap.back();
      heap.pop_back();
      if (e.dist[i] != kInf || t > tentative[i])
        continue;
      const std::int32_t lx = static_cast<std::int32_t>(i % static_cast<std::uint32_t>(e.side));
      const std::int32_t ly = static_cast<std::int32_t>(i / static_cast<std::uint32_t>(e.side) %
                                                        static_cast<std::uint32_t>(e.side));
      const std::int32_t lz = static_cast<std::int32_t>(
          i / (static_cast<std::uint32_t>(e.side) * static_cast<std::uint32_t>(e.side)));
      // A cell on the border of the box stays unsettled (its neighbours may lie outside): every
      // settled cell then has its exact cost, as in a Dijkstra over the whole map.
      if (lx == 0 || ly == 0 || lx == e.side - 1 || ly == e.side - 1 ||
          (rz > 0 && (lz == 0 || lz == e.layers - 1)))
        break;
      e.dist[i] = t;
      ++pops;
      const std::uint32_t u = static_cast<std::uint32_t>(
          static_cast<std::int64_t>(start_v) + (lx - r) +
          static_cast<std::int64_t>(px) * ((ly - r) + static_cast<std::int64_t>(py) * (lz - rz)));
      Hood h;
      gather(u, h);
      for (const Move& m : moves) {
        const double c = edge(h, m);
        if (c == kInf)
          continue;
        const std::size_t j = e.index(lx + m.dx, ly + m.dy, lz + m.dz);
        if (e.dist[j] == kInf && t + c < tentative[j]) {
          tentative[j] = t + c;
          heap.emplace_back(t + c, static_cast<std::uint32_t>(j));
          std::push_heap(heap.begin(), heap.end(), later);
        }
      }
    }
    double extra = kInf;
    for (std::int32_t lz = 0; lz < e.layers; ++lz) {
      for (std::int32_t ly = 0; ly < e.side; ++ly) {
        for (std::int32_t lx = 0; lx < e.side; ++lx) {
          const std::size_t i = e.index(lx, ly, lz);
          if (e.dist[i] == kInf && tentative[i] != kInf) {
            extra = std::min(
                extra, tentative[i] - params.free_cost * octile_distance(lx - r, ly - r, lz - rz));
          }
        }
      }
    }
    if (extra == kInf)
      return e;  // no way out of the settled cells: only the one-move bound holds beyond them
    e.active = true;
    e.extra = std::max(e.extra, extra);
    return e;
  }
  /// By how much h can drop anywhere from `a` to `b`, two start regions of the same start.
  [[nodiscard]] double max_drop(const Escape& a, const Escape& b) const {
    double drop = a.extra - b.extra;  // far from the start
    const Escape& box = a.active ? a : b;
    if (!box.active)
      return drop;
    const std::int32_t r = box.side / 2, rz = box.layers / 2;
    for (std::int32_t lz = 0; lz < box.layers; ++lz) {
      for (std::int32_t ly = 0; ly < box.side; ++ly) {
        for (std::int32_t lx = 0; lx < box.side; ++lx) {
          if (lx == r && ly == r && lz == rz)
            continue;  // h(start) = 0 in both
          const std::size_t i = box.index(lx, ly, lz);
          const double oct = params.free_cost * octile_distance(lx - r, ly - r, lz - rz);
          const double ha = std::min(a.active ? a.dist[i] : kInf, oct + a.extra);
          const double hb = std::min(b.active ? b.dist[i] : kInf, oct + b.extra);
          if (ha != kInf)
            drop = std::max(drop, ha - hb);
        }
      }
    }
    return drop;
  }
  [[nodiscard]] detail::Key calculate_key_at(const detail::Values& n, std::int32_t x,
                                             std::int32_t y, std::int32_t z) const {
    const double m = std::min(n.g, n.rhs);
    return detail::Key{detail::coarse_k1(m + heuristic_at(x, y, z) + km), detail::tie_key(n)};
  }
  [[nodiscard]] detail::Key calculate_key_at(std::uint32_t v, std::int32_t x, std::int32_t y,
                                             std::int32_t z) const {
    return calculate_key_at(search.values(v), x, y, z);
  }
  [[nodiscard]] detail::Key calculate_key(std::uint32_t v) const {
    std::int32_t x, y, z;
    decode(v, x, y, z);
    return calculate_key_at(v, x, y, z);
  }
  [[nodiscard]] double min_successor(std::uint32_t u) const {
    Hood h;
    gather(u, h);
    double best = kInf;
    for (const Move& m : moves) {
      const double c = edge(h, m);
      if (c == kInf)
        continue;
      best = std::min(best, c + search.g(neighbour(u, m)));
    }
    return best;
  }
  void update_vertex(std::uint32_t u, const detail::Values& x) {
    std::int32_t px_, py_, pz_;
    decode(u, px_, py_, pz_);
    update_vertex_at(u, x, px_, py_, pz_);
  }
  /// UpdateVertex(u) with u's new values x (g and rhs) and padded coordinates: queued with its
  /// key when inconsistent, out of the queue (storing g = rhs) when consistent.
  void update_vertex_at(std::uint32_t u, const detail::Values& x, std::int32_t px_,
                        std::int32_t py_, std::int32_t pz_) {
    if (x.g != x.rhs) {
      search.set_queued(u, x, calculate_key_at(x, px_, py_, pz_));
      ++stats.queue_updates;
    } else if (search.queued(u)) {
      search.set_consistent(u, x.g);
      ++stats.queue_updates;
    }
  }
  void reset_search() { search.clear(); }
  /// A fresh search: every g and rhs forgotten, k_m = 0, the start region made anew.
  void initialise() {
    reset_search();
    run_expansions = 0;
    crossing_next = crossing_trigger;
    crossing.deactivate();
    crossing_k = 0;
    crossing_tried = false;
    crossing_weakened = false;
    km = 0.0;
    last_px = start_px;
    last_py = start_py;
    last_pz = start_pz;
    escape = make_escape();
    escape_dirty = false;
    update_vertex(goal_v, detail::Values{kInf, 0.0});
    fresh = false;
  }
  /// k_m absorbs the changes of the heuristic since keys were last computed, keeping every queued
  /// key a lower bound: by how much h(s) can drop for any s. When the start moved from a to b that
  /// is at most C_f octile(a, b) + E(a) (h_a <= C_f octile(a, s) + E(a) and h_b >= C_f
  /// octile(b, s)); when only costs near the start changed, the largest drop between the two
  /// start regions, computed cell by cell.
  void sync_start() {
    if (last_px != start_px || last_py != start_py || last_pz != start_pz) {
      // With the crossing bound, h_U drops by at most C_f octile(a, b) + w (K(a) - K(b))^+, and
      // the maximum of two heuristics by at most the larger of their drops.
      double extra = escape.extra;
      if (crossing.active()) {
        const std::uint32_t k_new = crossing.k_for(start_v);
        if (crossing_k > k_new)
          extra = std::max(extra, crossing_weight() * (crossing_k - k_new));
        crossing_k = k_new;
      }
      km += params.free_cost *
                octile_distance(last_px - start_px, last_py - start_py, last_pz - start_pz) +
            extra;
      last_px = start_px;
      last_py = start_py;
      last_pz = start_pz;
      escape = make_escape();
    } else if (escape_dirty) {
      Escape next = make_escape();
      km += std::max(0.0, max_drop(escape, next));
      escape = std::move(next);
    }
    escape_dirty = false;
  }
  /// Marks the start region stale when a changed cost lies in it (or next to it).
  void note_changes_near_start(const std::vector<std::uint32_t>& changed) {
    if (!start)
      return;
    const std::int32_t r = escape_radius() + 1;
    for (const std::uint32_t v : changed) {
      std::int32_t x, y, z;
      decode(v, x, y, z);
      if (std::abs(x - start_px) <= r && std::abs(y - start_py) <= r &&
          std::abs(z - start_pz) <= r) {
        escape_dirty = true;
        return;
      }
    }
  }
  /// Expansions per turn when plan() races a fresh search against a repair.
  static constexpr std::uint64_t kRaceChunk = 256;
  /// How a run of compute_shortest_path() ended.
  enum class RunEnd { finished, stopped, safety_net, budget };
  /// D* Lite's main loop. It runs until the start is consistent and no queued key is below the
  /// start's (the basic version's condition: the start's g is then final, not only its rhs). With
  /// `expand_ties` it also expands every vertex whose k1 equals the start's up to rounding.
  /// `run_expansions` counts the expansions of this search since plan() began (or since it was
  /// made, for a racing fresh search). With `safety_net`, a run past twice the vertex slots the
  /// search holds (plus 1024) ends with RunEnd::safety_net: every expanded vertex holds a slot,
  /// and D* Lite expands a vertex at most twice per call. With `budget` > 0 it ends with
  /// RunEnd::budget after that many expansions; it resumes where it stopped.
  RunEnd compute_shortest_path(const StopCondition& stop, bool expand_ties = false,
                               bool safety_net = false, std::uint64_t budget = 0) {
    std::uint64_t iterations = 0;
    const std::uint64_t first_expansion = stats.expansions;
    while (!search.empty()) {
      const detail::Key top = search.top_key();
      const detail::Values sv = search.values(start_v);
      const detail::Key ks = calculate_key_at(sv, start_px, start_py, start_pz);
      const bool below = expand_ties ? top.k1 <= ks.k1 + 1e-9 * std::max(1.0, std::abs(ks.k1))
                                     : search.before(top, ks);
      if (!below && sv.rhs == sv.g)
        break;
      if (stop && (iterations++ & 255u) == 0 && stop())
        return RunEnd::stopped;
      if (budget != 0 && stats.expansions - first_expansion >= budget)
        return RunEnd::budget;
      if (safety_net && run_expansions > 2 * search.slots() + 1024)
        return RunEnd::safety_net;
      if (!crossing_tried && run_expansions >= crossing_next)
        build_crossing(run_expansions);
      const std::uint32_t u = search.top();
      const detail::Values ux = search.values(u);
      std::int32_t ux_, uy_, uz_;
      decode(u, ux_, uy_, uz_);
      const detail::Key k_new = calculate_key_at(ux, ux_, uy_, uz_);
      Hood h;
      if (search.before(top, k_new)) {
        search.set_queued(u, ux, k_new);
        ++stats.queue_updates;
      } else if (ux.g > ux.rhs) {
        const double gu = ux.rhs;
        search.set_consistent(u, gu);
        ++stats.queue_updates;
        ++stats.expansions;
        ++run_expansions;
        // Only neighbours whose rhs drops change; start and k_m are fixed within this loop, so
        // the others' queue entries stay valid.
        gather(u, h);
        for (const Move& m : moves) {
          const double c = edge(h, m);
          if (c == kInf)
            continue;
          const std::uint32_t s = neighbour(u, m);
          if (s == goal_v)
            continue;
          detail::Values sx = search.values(s);
          // Lowered only by more than rounding (2^-40 of the value): two paths of equal cost
          // summed in different orders differ by a few ulps, and lowering by them re-expands
          // the vertex and everything resting on it (the stress campaign saw repairs expand
          // 2.3 times the vertices they touched on depot.yaml). rhs then stays within 2^-40
          // of the least successor value, the cost within far less than the 1e-9 checked.
          if (c + gu < sx.rhs && (sx.rhs == kInf || sx.rhs - (c + gu) > 0x1p-40 * sx.rhs)) {
            sx.rhs = c + gu;
            update_vertex_at(s, sx, ux_ + m.dx, uy_ + m.dy, uz_ + m.dz);
          }
        }
      } else {
        const double g_old = ux.g;
        search.set_values(u, detail::Values{kInf, ux.rhs});  // still queued; key fixed below
        ++stats.expansions;
        ++run_expansions;
        gather(u, h);
        for (const Move& m : moves) {
          const double c = edge(h, m);
          if (c == kInf)
            continue;
          const std::uint32_t s = neighbour(u, m);
          if (s == goal_v)
            continue;
          detail::Values sx = search.values(s);
          // s rested on u: its rhs is c + g_old, or up to 2^-40 above it when u was lowered by
          // less than that without lowering s (see the overconsistent case).
          const double via_u = c + g_old;
          if (sx.rhs >= via_u && sx.rhs - via_u <= 0x1p-40 * sx.rhs) {
            const double recomputed = min_successor(s);
            if (recomputed != sx.rhs) {
              sx.rhs = recomputed;
              update_vertex_at(s, sx, ux_ + m.dx, uy_ + m.dy, uz_ + m.dz);
            }
          }
        }
        double rhs_u = ux.rhs;
        if (u != goal_v && rhs_u == g_old)
          rhs_u = min_successor(u);
        update_vertex_at(u, detail::Values{kInf, rhs_u}, ux_, uy_, uz_);
      }
    }
    return RunEnd::finished;
  }
  /// Follows the g values from the start to the goal: from each vertex, the move minimising
  /// c(s, s') + g(s'). After compute_shortest_path() this is a shortest path (D* Lite's theorem);
  /// the walk also checks it, so that rounding ties between a vertex on the path and a stale one
  /// can never yield a wrong path or a cycle: every step must keep c + g(s') == g(s) (up to
  /// rounding), so g strictly decreases. Returns false, with `out` emptied, when the check fails.
  [[nodiscard]] bool extract_path(PlanResult& out) const {
    out.cells.clear();
    out.cost = out.length_cells = 0.0;
    std::uint32_t v = start_v;
    out.cells.push_back(cell_of(v));
    while (v != goal_v) {
      double best = kInf, best_cost = kInf, best_step = 0.0;
      std::uint32_t next = v;
      Hood h;
      gather(v, h);
      for (const Move& m : moves) {
        const double c = edge(h, m);
        if (c == kInf)
          continue;
        const std::uint32_t s = neighbour(v, m);
        const double value = c + search.g(s);
        if (value < best) {
          best = value;
          best_cost = c;
          best_step = m.step;
          next = s;
        }
      }
      const double here = search.g(v);
      if (best == kInf || !(search.g(next) < here) ||
          std::abs(best - here) > 1e-9 * std::max(1.0, here)) {
        out.cells.clear();
        out.cost = out.length_cells = 0.0;
        return false;
      }
      out.cost += best_cost;
      out.length_cells += best_step;
      v = next;
      out.cells.push_back(cell_of(v));
    }
    const GridGeometry& geo = grid.geometry();
    out.length_m = out.length_cells * geo.resolution_m;
    out.points.reserve(out.cells.size());
    for (const Cell& c : out.cells)
      out.points.push_back(geo.to_world(c));
    return true;
  }

  // ---- map ----
  void build(OccupancyGrid new_grid, const CostParams& new_params) {
    grid = std::move(new_grid);
    params = new_params;
    const GridGeometry& geo = grid.geometry();
    pad_z = geo.is_2d() ? 0 : 1;
    px = geo.size_x + 2;
    py = geo.size_y + 2;
    pz = geo.size_z + 2 * pad_z;
    ox = 1;
    oy = 1;
    oz = pad_z;
    const std::size_t n = box_size();
    make_moves();
    make_codes();
    code.assign(n, 0);
    // The cost layer in slabs of layers (rows in 2D), so that the scratch space of the risk
    // passes stays a small fraction of the grid.
    std::vector<std::uint32_t> unused;
    recompute_costs_in_slabs({Cell{0, 0, 0}, Cell{geo.size_x - 1, geo.size_y - 1, geo.size_z - 1}},
                             unused,
                             /*record=*/false);
    scratch = std::vector<std::int32_t>();
    search.reset(n);
    start.reset();
    goal.reset();
    km = 0.0;
    fresh = true;
    has_map = true;
  }

  [[nodiscard]] std::size_t box_size() const {
    return static_cast<std::size_t>(px) * static_cast<std::size_t>(py) *
           static_cast<std::size_t>(pz);
  }

  /// The moves and neighbourhood offsets of the current box sizes.
  void make_moves() {
    auto off = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
      return static_cast<std::ptrdiff_t>(x) +
             static_cast<std::ptrdiff_t>(px) *
                 (static_cast<std::ptrdiff_t>(y) + static_cast<std::ptrdiff_t>(py) * z);
    };
    auto hood_index = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
      return (x + 1) + 3 * (y + 1) + 9 * (z + pad_z);
    };
    hood_offsets.clear();
    for (std::int32_t dz = -pad_z; dz <= pad_z; ++dz) {
      for (std::int32_t dy = -1; dy <= 1; ++dy) {
        for (std::int32_t dx = -1; dx <= 1; ++dx)
          hood_offsets.push_back(off(dx, dy, dz));
      }
    }
    hood_centre = hood_index(0, 0, 0);
    moves.clear();
    for (std::int32_t dz = -pad_z; dz <= pad_z; ++dz) {
      for (std::int32_t dy = -1; dy <= 1; ++dy) {
        for (std::int32_t dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0 && dz == 0)
            continue;
          Move m;
          m.dx = dx;
          m.dy = dy;
          m.dz = dz;
          m.offset = off(dx, dy, dz);
          m.step = std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
          m.hood = hood_index(dx, dy, dz);
          // The box spanned by the move: every cell u + (ax, ay, az), a_i in {0, d_i}, but u.
          for (std::int32_t az : {0, dz}) {
            for (std::int32_t ay : {0, dy}) {
              for (std::int32_t ax : {0, dx})
                m.mask |= 1u << hood_index(ax, ay, az);
            }
          }
          m.mask &= ~(1u << hood_centre);
          moves.push_back(m);
        }
      }
    }
  }

  /// recompute_costs over `region` cut into slabs of 16 layers (rows in 2D), so that the scratch
  /// space of the risk passes stays small for large regions.
  void recompute_costs_in_slabs(const detail::CellBox& region, std::vector<std::uint32_t>& changed,
                                bool record = true) {
    const std::int32_t slab = 16;
    if (region.lo.z == region.hi.z) {
      for (std::int32_t y0 = region.lo.y; y0 <= region.hi.y; y0 += slab) {
        detail::CellBox b = region;
        b.lo.y = y0;
        b.hi.y = std::min(y0 + slab - 1, region.hi.y);
        recompute_costs(b, changed, record);
      }
    } else {
      for (std::int32_t z0 = region.lo.z; z0 <= region.hi.z; z0 += slab) {
        detail::CellBox b = region;
        b.lo.z = z0;
        b.hi.z = std::min(z0 + slab - 1, region.hi.z);
        recompute_costs(b, changed, record);
      }
    }
  }

  // ---- updates ----
  /// A box of changed cells and how far around it costs may change.
  struct Region {
    detail::CellBox box;
    std::int32_t margin;
  };
  /// A change of occupancy moves the risk of the cells around it; a change between free and
  /// unknown only the cell's own cost.
  [[nodiscard]] Region region_of_change(const Cell& c, CellState before, CellState after) const {
    const bool occupancy = (before == CellState::occupied) != (after == CellState::occupied);
    return Region{detail::CellBox{c, c}, occupancy ? params.risk_radius_cells : 0};
  }
  /// Recomputes C(v) around every region (one bounding box when the regions are dense, else box
  /// by box); appends the vertices whose cost changed.
  void recompute_regions(const std::vector<Region>& regions, std::vector<std::uint32_t>& changed) {
    if (regions.empty())
      return;
    const GridGeometry& geo = grid.geometry();
    detail::CellBox bounds =
        detail::grow_and_clip(regions.front().box, regions.front().margin, geo);
    std::size_t separate_volume = 0;
    for (const Region& r : regions) {
      const detail::CellBox b = detail::grow_and_clip(r.box, r.margin, geo);
      separate_volume += detail::volume(b);
      bounds.lo = Cell{std::min(bounds.lo.x, b.lo.x), std::min(bounds.lo.y, b.lo.y),
                       std::min(bounds.lo.z, b.lo.z)};
      bounds.hi = Cell{std::max(bounds.hi.x, b.hi.x), std::max(bounds.hi.y, b.hi.y),
                       std::max(bounds.hi.z, b.hi.z)};
    }
    if (detail::volume(bounds) <= 4 * separate_volume) {
      recompute_costs_in_slabs(bounds, changed);
    } else {
      for (const Region& r : regions)
        recompute_costs_in_slabs(detail::grow_and_clip(r.box, r.margin, geo), changed);
    }
  }
  /// After cost changes: every move whose cost or legality changed has both ends within one cell
  /// of a changed cell, so those vertices (and the `seeds`) get their rhs recomputed and their
  /// queue entries updated. Nothing to do before the first search.
  void repair(const std::vector<std::uint32_t>& changed, const std::vector<std::uint32_t>& seeds) {
    if (fresh || (changed.empty() && seeds.empty()))
      return;
    note_changes_near_start(changed);
    sync_start();
    if (crossing_weakened)
      drop_crossing();
    std::vector<std::uint32_t> affected = seeds;
    affected.reserve(seeds.size() + changed.size() * (moves.size() + 1));
    for (const std::uint32_t v : changed) {
      affected.push_back(v);
      for (const Move& m : moves)
        affected.push_back(neighbour(v, m));
    }
    std::sort(affected.begin(), affected.end());
    affected.erase(std::unique(affected.begin(), affected.end()), affected.end());
    for (const std::uint32_t v : affected) {
      if (!interior(v))
        continue;
      detail::Values x = search.values(v);
      x.rhs = v == goal_v ? 0.0 : min_successor(v);  // the goal's rhs is 0 by definition
      update_vertex(v, x);  // also re-keys a queued vertex for the current k_m
    }
  }

  /// The shift, in whole cells, from `from`'s cells to `to`'s (to's cell c is from's cell
  /// c + shift), or nullopt when the resolutions, the dimensionality or the cell alignment
  /// differ (origins must be whole cells apart, within 1e-6 of a cell).
  static std::optional<Cell> alignment(const GridGeometry& from, const GridGeometry& to) {
    if (from.is_2d() != to.is_2d())
      return std::nullopt;
    const double res = from.resolution_m;
    if (std::abs(to.resolution_m - res) > 1e-9 * res)
      return std::nullopt;
    std::int32_t d[3] = {0, 0, 0};
    const double delta[3] = {to.origin_m.x - from.origin_m.x, to.origin_m.y - from.origin_m.y,
                             to.origin_m.z - from.origin_m.z};
    for (int axis = 0; axis < (from.is_2d() ? 2 : 3); ++axis) {
      const double t = delta[axis] / res;
      const double r = std::round(t);
      if (!(std::abs(t - r) <= 1e-6) || std::abs(r) > 1e9)
        return std::nullopt;
      d[axis] = static_cast<std::int32_t>(r);
    }
    return Cell{d[0], d[1], d[2]};
  }

  /// update_map(): `shift` is the old cell index of the new cell (0, 0, 0). Same bounds are the
  /// special case with nothing added or dropped.
  void resize(OccupancyGrid new_grid, const Cell& shift) {
    const GridGeometry og = grid.geometry();
    const GridGeometry ng = new_grid.geometry();
    // Boxes in the new map's cell coordinates.
    const detail::CellBox new_win{Cell{}, Cell{ng.size_x - 1, ng.size_y - 1, ng.size_z - 1}};
    const detail::CellBox old_win{
        Cell{-shift.x, -shift.y, -shift.z},
        Cell{og.size_x - 1 - shift.x, og.size_y - 1 - shift.y, og.size_z - 1 - shift.z}};
    const std::optional<detail::CellBox> overlap = intersect(new_win, old_win);
    if (!overlap) {
      // Nothing of the old map remains: a new map, with start and goal cleared.
      build(std::move(new_grid), params);
      return;
    }
    if (!fresh && start)
      sync_start();   // k_m is brought up to date while the start's coordinates are valid
    drop_crossing();  // its vertex numbering and its cells change

    // 1. Cells that leave the map lose their values (still in the old layout).
    for (const detail::CellBox& b : difference(old_win, new_win)) {
      for_each_cell(b, [&](const Cell& c) {
        const std::uint32_t v = vertex(Cell{c.x + shift.x, c.y + shift.y, c.z + shift.z});
        search.forget(v);
        code[v] = 0;
      });
    }

    // 2. Place the new window in the box, reallocating it when it does not fit. `t` is how far
    //    the padded coordinates of the kept cells move.
    const std::int32_t new_size[3] = {ng.size_x, ng.size_y, ng.size_z};
    std::int32_t box[3] = {px, py, pz};
    std::int32_t org[3] = {ox + shift.x, oy + shift.y, oz + shift.z};  // in the current box
    const int axes = pad_z == 0 ? 2 : 3;
    bool fits = true;
    for (int a = 0; a < axes; ++a)
      fits = fits && org[a] >= 1 && org[a] + new_size[a] + 1 <= box[a];
    Cell t{};
    if (fits) {
      ox = org[0];
      oy = org[1];
      oz = org[2];
    } else {
      std::int32_t new_box[3] = {1, 1, 1}, new_org[3] = {0, 0, 0};
      for (int with_slack = 1; with_slack >= 0; --with_slack) {
        for (int a = 0; a < axes; ++a) {
          const std::int32_t slack = with_slack ? std::max(8, new_size[a] / 4) : 0;
          const std::int32_t lo_pad = org[a] - 1 < 0 ? 1 + slack : std::min(org[a], 1 + slack);
          const std::int32_t hi_room = box[a] - org[a] - new_size[a];
          const std::int32_t hi_pad = hi_room < 1 ? 1 + slack : std::min(hi_room, 1 + slack);
          new_org[a] = lo_pad;
          new_box[a] = lo_pad + new_size[a] + hi_pad;
        }
        const double cells = static_cast<double>(new_box[0]) * static_cast<double>(new_box[1]) *
                             static_cast<double>(new_box[2]);
        if (cells < static_cast<double>(std::numeric_limits<std::uint32_t>::max()))
          break;
      }
      t = Cell{new_org[0] - org[0], new_org[1] - org[1], axes == 3 ? new_org[2] - org[2] : 0};
      relayout(new_box, t, *overlap, shift);
      ox = new_org[0];
      oy = new_org[1];
      oz = axes == 3 ? new_org[2] : 0;
    }

    // 3. The new grid; start and goal in its cell coordinates.
    const OccupancyGrid old_grid = std::exchange(grid, std::move(new_grid));
    last_px += t.x;
    last_py += t.y;
    last_pz += t.z;
    if (goal) {
      const Cell g{goal->x - shift.x, goal->y - shift.y, goal->z - shift.z};
      if (ng.contains(g)) {
        goal = g;
        goal_v = vertex(g);
      } else {
        goal.reset();
        fresh = true;
      }
    }
    if (start) {
      const Cell c{start->x - shift.x, start->y - shift.y, start->z - shift.z};
      if (ng.contains(c)) {
        start = c;
        start_v = vertex(c);
        decode(start_v, start_px, start_py, start_pz);
      } else {
        start.reset();
        fresh = true;  // k_m cannot follow a start that left the map
      }
    }

    // 4. Costs: the new cells and the old ones within the risk radius of them, the strips along
    //    the sides that shrank (their risk from cells that left), and changed states.
    std::vector<Region> regions;
    const std::int32_t r = params.risk_radius_cells;
    for (const detail::CellBox& b : difference(new_win, old_win))
      regions.push_back(Region{b, r});
    std::vector<std::uint32_t> seeds;
    for (const detail::CellBox& b : sides_that_shrank(new_win, old_win)) {
      regions.push_back(Region{b, r});
      for_each_cell(b, [&](const Cell& c) { seeds.push_back(vertex(c)); });
    }
    // Changed states of the kept cells: whole rows compared at once, cells only in rows that
    // differ, so that an unchanged map costs little more than a memory scan.
    const std::size_t run = static_cast<std::size_t>(overlap->hi.x - overlap->lo.x + 1);
    for (std::int32_t z = overlap->lo.z; z <= overlap->hi.z; ++z) {
      for (std::int32_t y = overlap->lo.y; y <= overlap->hi.y; ++y) {
        const CellState* after = grid.cells().data() + ng.index(Cell{overlap->lo.x, y, z});
        const CellState* before = old_grid.cells().data() +
                                  og.index(Cell{overlap->lo.x + shift.x, y + shift.y, z + shift.z});
        if (std::memcmp(after, before, run) == 0)
          continue;
        for (std::size_t i = 0; i < run; ++i) {
          if (after[i] != before[i]) {
            const Cell c{overlap->lo.x + static_cast<std::int32_t>(i), y, z};
            regions.push_back(region_of_change(c, before[i], after[i]));
          }
        }
      }
    }
    std::vector<std::uint32_t> changed;
    recompute_regions(regions, changed);
    // A new cell more than one cell away from the old map has only new neighbours, all with
    // g = rhs = infinity: it stays consistent, and repairing it would cost time in proportion
    // to the new area for nothing. Only the seam between old and new cells is repaired.
    const detail::CellBox seam{Cell{old_win.lo.x - 1, old_win.lo.y - 1, old_win.lo.z - pad_z},
                               Cell{old_win.hi.x + 1, old_win.hi.y + 1, old_win.hi.z + pad_z}};
    changed.erase(std::remove_if(changed.begin(), changed.end(),
                                 [&](std::uint32_t v) { return !contains(seam, cell_of(v)); }),
                  changed.end());
    repair(changed, seeds);
  }

  static bool contains(const detail::CellBox& b, const Cell& c) {
    return c.x >= b.lo.x && c.y >= b.lo.y && c.z >= b.lo.z && c.x <= b.hi.x && c.y <= b.hi.y &&
           c.z <= b.hi.z;
  }

  /// Reallocates the box with sizes `new_box`; kept cells (`overlap`, new cell coordinates) move
  /// by `t` in padded coordinates, keeping their costs, g, rhs and queue entries.
  void relayout(const std::int32_t new_box[3], const Cell& t, const detail::CellBox& overlap,
                const Cell& shift) {
    const std::int32_t opx = px, opy = py;
    const auto old_index = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
      return static_cast<std::size_t>(x) +
             static_cast<std::size_t>(opx) *
                 (static_cast<std::size_t>(y) + static_cast<std::size_t>(opy) * z);
    };
    const std::int32_t npx = new_box[0], npy = new_box[1], npz = new_box[2];
    const std::size_t n = static_cast<std::size_t>(npx) * static_cast<std::size_t>(npy) *
                          static_cast<std::size_t>(npz);
    const auto new_index = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
      return static_cast<std::uint32_t>(
          static_cast<std::size_t>(x + t.x) +
          static_cast<std::size_t>(npx) *
              (static_cast<std::size_t>(y + t.y) + static_cast<std::size_t>(npy) * (z + t.z)));
    };
    std::vector<std::uint16_t> new_code(n, 0);
    // The kept cells, row by row, in the old box's padded coordinates.
    const std::int32_t run = overlap.hi.x - overlap.lo.x + 1;
    for (std::int32_t z = overlap.lo.z; z <= overlap.hi.z; ++z) {
      for (std::int32_t y = overlap.lo.y; y <= overlap.hi.y; ++y) {
        const std::int32_t x0 = overlap.lo.x + shift.x + ox;
        const std::int32_t y0 = y + shift.y + oy;
        const std::int32_t z0 = z + shift.z + oz;
        const std::size_t from = old_index(x0, y0, z0);
        const std::size_t to = new_index(x0, y0, z0);
        std::copy_n(code.begin() + static_cast<std::ptrdiff_t>(from), run,
                    new_code.begin() + static_cast<std::ptrdiff_t>(to));
      }
    }
    const auto map = [&](std::uint32_t v) {
      std::int32_t x, y, z;
      decode(v, x, y, z);  // still the old box
      return new_index(x, y, z);
    };
    // Touched vertices that are kept keep their values and queue entries; the others were reset
    // in resize().
    const detail::CellBox kept{
        Cell{overlap.lo.x + shift.x + ox, overlap.lo.y + shift.y + oy, overlap.lo.z + shift.z + oz},
        Cell{overlap.hi.x + shift.x + ox, overlap.hi.y + shift.y + oy,
             overlap.hi.z + shift.z + oz}};
    const auto keep = [&](std::uint32_t v) {
      std::int32_t x, y, z;
      decode(v, x, y, z);  // still the old box
      return x >= kept.lo.x && x <= kept.hi.x && y >= kept.lo.y && y <= kept.hi.y &&
             z >= kept.lo.z && z <= kept.hi.z;
    };
    detail::SearchState moved = search.relabelled(n, keep, map);
    start_px += t.x;
    start_py += t.y;
    start_pz += t.z;
    escape.cx += t.x;  // the start region's table is relative to its centre
    escape.cy += t.y;
    escape.cz += t.z;
    code = std::move(new_code);
    search = std::move(moved);
    px = npx;
    py = npy;
    pz = npz;
    make_moves();
  }

  static std::optional<detail::CellBox> intersect(const detail::CellBox& a,
                                                  const detail::CellBox& b) {
    const detail::CellBox i{
        Cell{std::max(a.lo.x, b.lo.x), std::max(a.lo.y, b.lo.y), std::max(a.lo.z, b.lo.z)},
        Cell{std::min(a.hi.x, b.hi.x), std::min(a.hi.y, b.hi.y), std::min(a.hi.z, b.hi.z)}};
    if (i.lo.x > i.hi.x || i.lo.y > i.hi.y || i.lo.z > i.hi.z)
      return std::nullopt;
    return i;
  }
  /// a minus b as at most six disjoint boxes.
  static std::vector<detail::CellBox> difference(const detail::CellBox& a,
                                                 const detail::CellBox& b) {
    const std::optional<detail::CellBox> i = intersect(a, b);
    if (!i)
      return {a};
    std::vector<detail::CellBox> out;
    detail::CellBox rest = a;
    for (std::int32_t Cell::*axis : {&Cell::x, &Cell::y, &Cell::z}) {
      if (rest.lo.*axis < i->lo.*axis) {
        detail::CellBox part = rest;
        part.hi.*axis = i->lo.*axis - 1;
        out.push_back(part);
      }
      if (rest.hi.*axis > i->hi.*axis) {
        detail::CellBox part = rest;
        part.lo.*axis = i->hi.*axis + 1;
        out.push_back(part);
      }
      rest.lo.*axis = i->lo.*axis;
      rest.hi.*axis = i->hi.*axis;
    }
    return out;
  }
  /// The one-cell-thick layers of `new_win` along each side where the old window extended
  /// beyond it: their neighbours left the map.
  static std::vector<detail::CellBox> sides_that_shrank(const detail::CellBox& new_win,
                                                        const detail::CellBox& old_win) {
    std::vector<detail::CellBox> out;
    for (std::int32_t Cell::*axis : {&Cell::x, &Cell::y, &Cell::z}) {
      if (old_win.lo.*axis < new_win.lo.*axis && old_win.hi.*axis >= new_win.lo.*axis) {
        detail::CellBox side = new_win;
        side.hi.*axis = new_win.lo.*axis;
        out.push_back(side);
      }
      if (old_win.hi.*axis > new_win.hi.*axis && old_win.lo.*axis <= new_win.hi.*axis) {
        detail::CellBox side = new_win;
        side.lo.*axis = new_win.hi.*axis;
        out.push_back(side);
      }
    }
    return out;
  }
  template <class F>
  static void for_each_cell(const detail::CellBox& b, F&& f) {
    for (std::int32_t z = b.lo.z; z <= b.hi.z; ++z) {
      for (std::int32_t y = b.lo.y; y <= b.hi.y; ++y) {
        for (std::int32_t x = b.lo.x; x <= b.hi.x; ++x)
          f(Cell{x, y, z});
      }
    }
  }

  /// Recomputes C(v) over `region`; appends the vertices whose cost changed.
  void recompute_costs(const detail::CellBox& region, std::vector<std::uint32_t>& changed,
                       bool record = true) {
    detail::for_each_obstacle_distance_sq(
        grid, params.risk_radius_cells, region, scratch, [&](const Cell& c, std::int32_t d2) {
          const std::uint32_t v = vertex(c);
          const std::uint16_t nc = code_for(grid.at(c), d2);
          if (nc != code[v]) {
            // A block or a weight lost: the crossing bound
            // may now overestimate.
            if ((code[v] == 0 && nc != 0) || (heavy_code[code[v]] && !heavy_code[nc]))
              crossing_weakened = true;
            code[v] = nc;
            if (record)
              changed.push_back(v);
          }
        });
  }
};

Planner::Planner() : impl_(std::make_unique<Impl>()) {}
Planner::~Planner() = default;
Planner::Planner(Planner&&) noexcept = default;
Planner& Planner::operator=(Planner&&) noexcept = default;
Planner::Planner(const Planner& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
Planner& Planner::operator=(const Planner& other) {
  if (this != &other)
    impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}

Status Planner::set_map(OccupancyGrid grid, const CostParams& params) {
  if (params.validate() != Status::ok || !grid.geometry().valid() ||
      grid.size() != grid.geometry().cell_count() || !all_states_valid(grid)) {
    return Status::invalid_parameters;
  }
  return guarded([&] { impl_->build(std::move(grid), params); });
}

Status Planner::guarded(const std::function<void()>& change) {
  try {
    change();
    return Status::ok;
  } catch (const std::bad_alloc&) {
    const std::size_t limit = impl_->search_memory_limit;
    const bool use_crossing = impl_->use_crossing;
    const std::uint64_t trigger = impl_->crossing_trigger;
    *impl_ = Impl{};  // releases everything: no half-built map is left behind
    impl_->search_memory_limit = limit;
    impl_->use_crossing = use_crossing;
    impl_->crossing_trigger = trigger;
    return Status::out_of_memory;
  }
}

std::uint64_t Planner::memory_estimate(const GridGeometry& g) {
  if (!g.valid())
    return 0;
  const std::uint64_t pad_z = g.is_2d() ? 0 : 2;
  const std::uint64_t box = (static_cast<std::uint64_t>(g.size_x) + 2) *
                            (static_cast<std::uint64_t>(g.size_y) + 2) *
                            (static_cast<std::uint64_t>(g.size_z) + pad_z);
  // The cost codes and the search state's page table per cell of the box; the grid copy, one
  // byte per cell. The search's own values grow with the cells it touches, on top of this.
  constexpr std::uint64_t page = detail::SearchState::kPageSize;
  return box * sizeof(std::uint16_t) + (box + page - 1) / page * sizeof(void*) +
         static_cast<std::uint64_t>(g.cell_count());
}

Status Planner::set_goal(const Cell& goal) {
  Impl& s = *impl_;
  if (!s.has_map)
    return Status::no_map;
  if (!s.grid.geometry().contains(goal))
    return Status::goal_out_of_map;
  s.goal = goal;
  s.goal_v = s.vertex(goal);
  s.fresh = true;
  return Status::ok;
}

Status Planner::set_start(const Cell& start) {
  Impl& s = *impl_;
  if (!s.has_map)
    return Status::no_map;
  if (!s.grid.geometry().contains(start))
    return Status::start_out_of_map;
  s.start = start;
  s.start_v = s.vertex(start);
  s.decode(s.start_v, s.start_px, s.start_py, s.start_pz);
  return Status::ok;
}

Status Planner::update_cells(std::span<const CellUpdate> updates) {
  Impl& s = *impl_;
  if (!s.has_map)
    return Status::no_map;
  const GridGeometry& geo = s.grid.geometry();
  for (const CellUpdate& u : updates) {
    if (!geo.contains(u.cell))
      return Status::cell_out_of_map;
    if (!valid_state(u.state))
      return Status::invalid_parameters;
  }
  return guarded([&] {
    std::vector<Impl::Region> regions;
    for (const CellUpdate& u : updates) {
      const CellState old = s.grid.at(u.cell);
      if (old == u.state)
        continue;
      s.grid.set(u.cell, u.state);
      regions.push_back(s.region_of_change(u.cell, old, u.state));
    }
    std::vector<std::uint32_t> changed;
    s.recompute_regions(regions, changed);
    s.repair(changed, {});
  });
}

Status Planner::update_map(OccupancyGrid grid) {
  Impl& s = *impl_;
  if (!s.has_map)
    return Status::no_map;
  const GridGeometry& ng = grid.geometry();
  if (!ng.valid() || grid.size() != ng.cell_count() || !all_states_valid(grid))
    return Status::invalid_parameters;
  const std::optional<Cell> shift = Impl::alignment(s.grid.geometry(), ng);
  if (!shift)
    return Status::map_mismatch;
  return guarded([&] { s.resize(std::move(grid), *shift); });
}

PlanResult Planner::plan(const StopCondition& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& s = *impl_;
  PlanResult out;
  s.stats = SearchStats{};
  auto finish = [&](Status st) {
    out.status = st;
    out.stats = s.stats;
    out.stats.elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };
  if (!s.has_map)
    return finish(Status::no_map);
  if (!s.goal)
    return finish(Status::no_goal);
  if (!s.start)
    return finish(Status::no_start);
  if (s.code[s.start_v] == 0)
    return finish(Status::start_occupied);
  if (s.code[s.goal_v] == 0)
    return finish(Status::goal_occupied);
  // One pass normally. If the path check fails (rounding left a tie between the start's key and
  // a stale vertex on the greedy walk), expand the ties; as a last resort search afresh (a fresh
  // search has no stale values).
  // A repair races a fresh search: the repair runs alone for its first kRaceChunk expansions
  // (most repairs end there), then the two take turns of kRaceChunk expansions each until one
  // is done; a fresh search that finishes first replaces the repair. A replan then costs at most
  // about twice what the cheaper of the two would alone: D* Lite searches from the goal, so a
  // change near the goal can invalidate most of its tree while a fresh search from the start
  // stays small. The safety net (a repair past twice the vertex slots it holds, which D* Lite
  // never needs) abandons the repair to the fresh search.
  const auto race = [&]() -> Status {
    using RunEnd = Impl::RunEnd;
    const RunEnd e = s.compute_shortest_path(stop, false, /*safety_net=*/true, Impl::kRaceChunk);
    if (e == RunEnd::finished || e == RunEnd::stopped)
      return e == RunEnd::finished ? Status::ok : Status::interrupted;
    bool repair_alive = e == RunEnd::budget;
    if (!repair_alive)
      ++s.stats.safety_restarts;
    // The fresh search gets what the memory bound leaves after the repair's state; its pages are
    // released when the race ends (its page table is kept), so a planner between plans holds
    // one search state.
    std::size_t spare_limit = 0;
    if (s.search_memory_limit != 0) {
      const std::size_t used = s.search.memory_bytes();
      if (repair_alive && used + (std::size_t{1} << 20) > s.search_memory_limit)
        return s.compute_shortest_path(stop, false, true) == RunEnd::finished ? Status::ok
                                                                              : Status::interrupted;
      spare_limit = used < s.search_memory_limit ? s.search_memory_limit - used : 1;
    }
    struct Release {
      Impl& s;
      ~Release() {
        s.spare.search.release_pages();
        s.spare.search.set_memory_limit(0);
        s.spare.crossing.deactivate();
      }
    } release{s};
    bool fresh_current = false;
    try {
      if (s.spare.search.capacity() != s.search.capacity())
        s.spare.search.reset(s.box_size());
      s.spare.search.set_memory_limit(spare_limit);
      s.swap_run(s.spare);
      fresh_current = true;
      s.initialise();
      // Now the fresh search is current and the repair waits in s.spare.
      while (true) {
        const RunEnd f =
            s.compute_shortest_path(stop, false, false, repair_alive ? Impl::kRaceChunk : 0);
        if (f == RunEnd::finished) {
          if (repair_alive)
            ++s.stats.fresh_wins;
          return Status::ok;  // the repair, left in s.spare, is released
        }
        if (f == RunEnd::stopped) {
          s.swap_run(s.spare);  // keep the repair: the next plan() resumes it
          fresh_current = false;
          if (!repair_alive)
            s.fresh = true;  // the repair had run away: start afresh next time
          return Status::interrupted;
        }
        s.swap_run(s.spare);  // the repair's turn
        fresh_current = false;
        const RunEnd r =
            s.compute_shortest_path(stop, false, /*safety_net=*/true, Impl::kRaceChunk);
        if (r == RunEnd::finished)
          return Status::ok;
        if (r == RunEnd::stopped)
          return Status::interrupted;
        if (r == RunEnd::safety_net) {
          ++s.stats.safety_restarts;
          repair_alive = false;
        }
        s.swap_run(s.spare);  // the fresh search's turn
        fresh_current = true;
      }
    } catch (const std::bad_alloc&) {
      // The fresh search found no room: the repair goes on alone (or, if it had run away, the
      // error reaches plan(), which searches afresh next time).
      if (fresh_current)
        s.swap_run(s.spare);
      if (!repair_alive)
        throw;
      return s.compute_shortest_path(stop, false, true) == RunEnd::finished ? Status::ok
                                                                            : Status::interrupted;
    }
  };
  const auto search = [&]() -> Status {
    bool repairing = !s.fresh;
    if (s.fresh) {
      s.initialise();
    } else {
      s.sync_start();
      s.run_expansions = 0;
    }
    for (int attempt = 0; attempt < 3; ++attempt) {
      if (attempt > 0)
        ++s.stats.repairs;
      if (attempt == 2)
        s.initialise();
      Status st = Status::ok;
      if (attempt == 0 && repairing) {
        st = race();
      } else {
        st = s.compute_shortest_path(stop, /*expand_ties=*/attempt == 1) == Impl::RunEnd::finished
                 ? Status::ok
                 : Status::interrupted;
      }
      if (st != Status::ok)
        return st;
      if (s.search.g(s.start_v) == kInf)
        return Status::no_path;
      if (s.extract_path(out))
        return Status::ok;
    }
    return Status::no_path;
  };
  // The search memory bound holds within plan() only (see set_search_memory_limit).
  struct Bound {
    detail::SearchState& state;
    ~Bound() { state.set_memory_limit(0); }
  } bound{s.search};
  s.search.set_memory_limit(s.search_memory_limit);
  try {
    return finish(search());
  } catch (const std::bad_alloc&) {
    // The queue or the path could not grow: the search state may be half updated, so the next
    // plan() starts afresh. The map is kept.
    s.fresh = true;
    out = PlanResult{};
    return finish(Status::out_of_memory);
  }
}

PlanResult Planner::plan(const Cell& start, const Cell& goal, const StopCondition& stop) {
  PlanResult out;
  if (!impl_->has_map) {
    out.status = Status::no_map;
    return out;
  }
  Status st = set_start(start);
  if (st == Status::ok && (!impl_->goal || !(*impl_->goal == goal)))
    st = set_goal(goal);
  if (st != Status::ok) {
    out.status = st;
    return out;
  }
  return plan(stop);
}

bool Planner::has_map() const {
  return impl_->has_map;
}
const OccupancyGrid& Planner::grid() const {
  return impl_->grid;
}
const CostParams& Planner::params() const {
  return impl_->params;
}
std::optional<Cell> Planner::start() const {
  return impl_->start;
}
std::optional<Cell> Planner::goal() const {
  return impl_->goal;
}

double Planner::cell_cost(const Cell& c) const {
  return impl_->cost_at(impl_->vertex(c));
}

void Planner::set_crossing_bound(bool on, std::uint64_t after_expansions) {
  impl_->use_crossing = on;
  impl_->crossing_trigger = after_expansions;
}
bool Planner::crossing_bound() const {
  return impl_->use_crossing;
}

void Planner::set_search_memory_limit(std::size_t bytes) {
  impl_->search_memory_limit = bytes;
}
std::size_t Planner::search_memory_limit() const {
  return impl_->search_memory_limit;
}

std::size_t Planner::memory_bytes() const {
  const Impl& s = *impl_;
  return s.code.capacity() * sizeof(std::uint16_t) + s.code_cost.capacity() * sizeof(double) +
         (s.free_code.capacity() + s.unknown_code.capacity()) * sizeof(std::uint16_t) +
         s.search.memory_bytes() + s.scratch.capacity() * sizeof(std::int32_t) +
         s.crossing.memory_bytes() + s.spare.search.memory_bytes() +
         s.spare.crossing.memory_bytes();
}

}  // namespace dsp
