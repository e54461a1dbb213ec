// D* Lite (Koenig & Likhachev 2002, the optimized version of Fig. 4) on the D*+ cost model.
//
// Layout: the grid is stored padded by one occupied cell on each side (x and y; z too in 3D), so
// that neighbours are found by adding a constant offset to a 32-bit vertex index, with no bounds
// checks: the padding has cost +infinity, which makes every move into or across it illegal.
// Per cell the planner keeps C(v), g and rhs (doubles) and a queue position (uint32): 28 bytes,
// plus the 1-byte state of the grid copy. Nothing is allocated per cell or per edge.
//
// The graph is undirected (c(u, v) == c(v, u), bit for bit), so Pred(u) == Succ(u).
#include "dsp/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "detail/key_queue.hpp"
#include "detail/obstacle_distance.hpp"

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
struct GR {
  double g = std::numeric_limits<double>::infinity();
  double rhs = std::numeric_limits<double>::infinity();
};

struct Hood {
  double c[27];
  std::uint32_t blocked;  ///< bit k set when cell k has cost +infinity
};

}  // namespace

struct Planner::Impl {
  // ---- map and cost layer ----
  bool has_map = false;
  OccupancyGrid grid;
  CostParams params;
  std::int32_t px = 0, py = 0, pz = 0;  // padded sizes
  std::int32_t pad_z = 0;               // 1 in 3D, 0 in 2D
  std::vector<Move> moves;
  std::vector<std::ptrdiff_t> hood_offsets;  // 9 or 27, cell k = (dx+1) + 3 (dy+1) + 9 (dz+1)
  int hood_centre = 4;
  std::vector<double> cost;  // C(v); +infinity for occupied and padding cells
  std::vector<std::int32_t> scratch;

  // ---- search state ----
  std::vector<GR> gr;  // g and rhs of a vertex side by side: one cache line serves both
  detail::KeyQueue queue;
  std::vector<std::uint32_t> touched;  // vertices with a finite g or rhs since the last reset
  std::optional<Cell> start, goal;
  std::uint32_t start_v = 0, goal_v = 0, last_v = 0;
  std::int32_t start_px = 0, start_py = 0, start_pz = 0;  // padded coordinates of the start
  double km = 0.0;
  bool fresh = true;  // the search must be initialised by the next plan()
  SearchStats stats;

  // ---- indexing ----
  [[nodiscard]] std::uint32_t vertex(const Cell& c) const {
    return static_cast<std::uint32_t>(
        (c.x + 1) + static_cast<std::int64_t>(px) *
                        ((c.y + 1) + static_cast<std::int64_t>(py) * (c.z + pad_z)));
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
    return Cell{x - 1, y - 1, z - pad_z};
  }
  [[nodiscard]] bool interior(std::uint32_t v) const {
    std::int32_t x, y, z;
    decode(v, x, y, z);
    return x > 0 && y > 0 && x < px - 1 && y < py - 1 && (pad_z == 0 || (z > 0 && z < pz - 1));
  }

  // ---- cost model ----
  void gather(std::uint32_t u, Hood& h) const {
    const double* c = cost.data() + u;
    h.blocked = 0;
    for (std::size_t k = 0; k < hood_offsets.size(); ++k) {
      h.c[k] = c[hood_offsets[k]];
      if (h.c[k] == kInf)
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
  /// C_f x octile distance from the start to padded coordinates (x, y, z).
  [[nodiscard]] double heuristic_at(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return params.free_cost * octile_distance(x - start_px, y - start_py, z - start_pz);
  }
  [[nodiscard]] double heuristic(std::uint32_t a, std::uint32_t b) const {
    std::int32_t ax, ay, az, bx, by, bz;
    decode(a, ax, ay, az);
    decode(b, bx, by, bz);
    return params.free_cost * octile_distance(ax - bx, ay - by, az - bz);
  }
  [[nodiscard]] detail::Key calculate_key_at(std::uint32_t v, std::int32_t x, std::int32_t y,
                                             std::int32_t z) const {
    const double m = std::min(gr[v].g, gr[v].rhs);
    return detail::Key{m + heuristic_at(x, y, z) + km, m};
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
      best = std::min(best, c + gr[neighbour(u, m)].g);
    }
    return best;
  }
  void update_vertex(std::uint32_t u) {
    std::int32_t x, y, z;
    decode(u, x, y, z);
    update_vertex_at(u, x, y, z);
  }
  /// UpdateVertex(u), with u's padded coordinates known to the caller.
  void update_vertex_at(std::uint32_t u, std::int32_t x, std::int32_t y, std::int32_t z) {
    const bool queued = queue.contains(u);
    if (gr[u].g != gr[u].rhs) {
      const detail::Key k = calculate_key_at(u, x, y, z);
      if (queued) {
        queue.update(u, k);
      } else {
        if (queue.position(u) == detail::kNeverQueued)
          touched.push_back(u);
        queue.insert(u, k);
      }
      ++stats.queue_updates;
    } else if (queued) {
      queue.remove(u);
      ++stats.queue_updates;
    }
  }
  void reset_search() {
    queue.clear();
    if (touched.size() * 4 > gr.size()) {
      std::fill(gr.begin(), gr.end(), GR{});
      queue.reset(gr.size());
    } else {
      for (const std::uint32_t v : touched) {
        gr[v].g = kInf;
        gr[v].rhs = kInf;
        queue.set_position_marker(v, detail::kNeverQueued);
      }
    }
    touched.clear();
  }
  void initialise() {
    reset_search();
    km = 0.0;
    last_v = start_v;
    gr[goal_v].rhs = 0.0;
    update_vertex(goal_v);
    fresh = false;
  }
  /// k_m absorbs the start's moves since the last repair, keeping queued keys lower bounds.
  void sync_start() {
    if (last_v != start_v) {
      km += heuristic(last_v, start_v);
      last_v = start_v;
    }
  }
  /// D* Lite's main loop. It runs until the start is consistent and no queued key is below the
  /// start's (the basic version's condition: the start's g is then final, not only its rhs). With
  /// `expand_ties` it also expands every vertex whose k1 equals the start's up to rounding.
  Status compute_shortest_path(const StopCondition& stop, bool expand_ties = false) {
    std::uint64_t iterations = 0;
    while (!queue.empty()) {
      const detail::Key top = queue.top_key();
      const detail::Key ks = calculate_key_at(start_v, start_px, start_py, start_pz);
      const bool below =
          expand_ties ? top.k1 <= ks.k1 + 1e-9 * std::max(1.0, std::abs(ks.k1)) : top < ks;
      if (!below && gr[start_v].rhs == gr[start_v].g)
        break;
      if (stop && (++iterations & 255u) == 0 && stop())
        return Status::interrupted;
      const std::uint32_t u = queue.top();
      std::int32_t ux, uy, uz;
      decode(u, ux, uy, uz);
      const detail::Key k_new = calculate_key_at(u, ux, uy, uz);
      Hood h;
      if (top < k_new) {
        queue.update(u, k_new);
        ++stats.queue_updates;
      } else if (gr[u].g > gr[u].rhs) {
        gr[u].g = gr[u].rhs;
        queue.remove(u);
        ++stats.queue_updates;
        ++stats.expansions;
        // Only neighbours whose rhs drops change; start and k_m are fixed within this loop, so
        // the others' queue entries stay valid.
        gather(u, h);
        for (const Move& m : moves) {
          const double c = edge(h, m);
          if (c == kInf)
            continue;
          const std::uint32_t s = neighbour(u, m);
          const double through_u = c + gr[u].g;
          if (s != goal_v && through_u < gr[s].rhs) {
            gr[s].rhs = through_u;
            update_vertex_at(s, ux + m.dx, uy + m.dy, uz + m.dz);
          }
        }
      } else {
        const double g_old = gr[u].g;
        gr[u].g = kInf;
        ++stats.expansions;
        gather(u, h);
        for (const Move& m : moves) {
          const double c = edge(h, m);
          if (c == kInf)
            continue;
          const std::uint32_t s = neighbour(u, m);
          if (s != goal_v && gr[s].rhs == c + g_old) {
            const double recomputed = min_successor(s);
            if (recomputed != gr[s].rhs) {
              gr[s].rhs = recomputed;
              update_vertex_at(s, ux + m.dx, uy + m.dy, uz + m.dz);
            }
          }
        }
        if (u != goal_v && gr[u].rhs == g_old)
          gr[u].rhs = min_successor(u);
        update_vertex_at(u, ux, uy, uz);
      }
    }
    return Status::ok;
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
        const double value = c + gr[s].g;
        if (value < best) {
          best = value;
          best_cost = c;
          best_step = m.step;
          next = s;
        }
      }
      const double here = gr[v].g;
      if (best == kInf || !(gr[next].g < here) ||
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
    const std::size_t n =
        static_cast<std::size_t>(px) * static_cast<std::size_t>(py) * static_cast<std::size_t>(pz);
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
    cost.assign(n, kInf);
    // The cost layer in slabs of layers (rows in 2D), so that the scratch space of the risk
    // passes stays a small fraction of the grid.
    std::vector<std::uint32_t> unused;
    const std::int32_t slab = 16;
    if (geo.is_2d()) {
      for (std::int32_t y0 = 0; y0 < geo.size_y; y0 += slab) {
        recompute_costs(
            {Cell{0, y0, 0}, Cell{geo.size_x - 1, std::min(y0 + slab, geo.size_y) - 1, 0}}, unused,
            /*record=*/false);
      }
    } else {
      for (std::int32_t z0 = 0; z0 < geo.size_z; z0 += slab) {
        recompute_costs({Cell{0, 0, z0},
                         Cell{geo.size_x - 1, geo.size_y - 1, std::min(z0 + slab, geo.size_z) - 1}},
                        unused, /*record=*/false);
      }
    }
    scratch = std::vector<std::int32_t>();
    gr.assign(n, GR{});
    queue.reset(n);
    touched.clear();
    start.reset();
    goal.reset();
    km = 0.0;
    fresh = true;
    has_map = true;
  }

  /// Recomputes C(v) over `region`; appends the vertices whose cost changed.
  void recompute_costs(const detail::CellBox& region, std::vector<std::uint32_t>& changed,
                       bool record = true) {
    detail::for_each_obstacle_distance_sq(
        grid, params.risk_radius_cells, region, scratch, [&](const Cell& c, std::int32_t d2) {
          const std::uint32_t v = vertex(c);
          const double nc = dsp::cell_cost(grid.at(c), d2, params);
          if (nc != cost[v]) {
            cost[v] = nc;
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
      grid.size() != grid.geometry().cell_count()) {
    return Status::invalid_parameters;
  }
  impl_->build(std::move(grid), params);
  return Status::ok;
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
  }
  // Apply the states; a change of occupancy moves the risk of the cells around it, a change
  // between free and unknown only the cell's own cost.
  struct Region {
    detail::CellBox box;
    std::int32_t margin;
  };
  std::vector<Region> regions;
  for (const CellUpdate& u : updates) {
    const CellState old = s.grid.at(u.cell);
    if (old == u.state)
      continue;
    s.grid.set(u.cell, u.state);
    const bool occupancy_changed = (old == CellState::occupied) != (u.state == CellState::occupied);
    regions.push_back(Region{detail::CellBox{u.cell, u.cell},
                             occupancy_changed ? s.params.risk_radius_cells : 0});
  }
  if (regions.empty())
    return Status::ok;

  detail::CellBox bounds = detail::grow_and_clip(regions.front().box, regions.front().margin, geo);
  std::size_t separate_volume = 0;
  for (const Region& r : regions) {
    const detail::CellBox b = detail::grow_and_clip(r.box, r.margin, geo);
    separate_volume += detail::volume(b);
    bounds.lo = Cell{std::min(bounds.lo.x, b.lo.x), std::min(bounds.lo.y, b.lo.y),
                     std::min(bounds.lo.z, b.lo.z)};
    bounds.hi = Cell{std::max(bounds.hi.x, b.hi.x), std::max(bounds.hi.y, b.hi.y),
                     std::max(bounds.hi.z, b.hi.z)};
  }
  std::vector<std::uint32_t> changed;
  if (detail::volume(bounds) <= 4 * separate_volume) {
    s.recompute_costs(bounds, changed);
  } else {
    for (const Region& r : regions) {
      s.recompute_costs(detail::grow_and_clip(r.box, r.margin, geo), changed);
    }
  }
  if (s.fresh || changed.empty())
    return Status::ok;

  // Every move whose cost or legality changed has both ends within one cell of a changed cell.
  s.sync_start();
  std::vector<std::uint32_t> affected;
  affected.reserve(changed.size() * (s.moves.size() + 1));
  for (const std::uint32_t v : changed) {
    affected.push_back(v);
    for (const Move& m : s.moves)
      affected.push_back(s.neighbour(v, m));
  }
  std::sort(affected.begin(), affected.end());
  affected.erase(std::unique(affected.begin(), affected.end()), affected.end());
  for (const std::uint32_t v : affected) {
    if (!s.interior(v))
      continue;
    if (v != s.goal_v)
      s.gr[v].rhs = s.min_successor(v);
    s.update_vertex(v);
  }
  return Status::ok;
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
  if (s.cost[s.start_v] == kInf)
    return finish(Status::start_occupied);
  if (s.cost[s.goal_v] == kInf)
    return finish(Status::goal_occupied);
  if (s.fresh) {
    s.initialise();
  } else {
    s.sync_start();
  }
  // One pass normally. If the path check fails (rounding left a tie between the start's key and
  // a stale vertex on the greedy walk), expand the ties; as a last resort search afresh (a fresh
  // search has no stale values).
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (attempt > 0)
      ++s.stats.repairs;
    if (attempt == 2)
      s.initialise();
    const Status st = s.compute_shortest_path(stop, /*expand_ties=*/attempt == 1);
    if (st != Status::ok)
      return finish(st);
    if (s.gr[s.start_v].g == kInf)
      return finish(Status::no_path);
    if (s.extract_path(out))
      return finish(Status::ok);
  }
  return finish(Status::no_path);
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
  return impl_->cost[impl_->vertex(c)];
}

std::size_t Planner::memory_bytes() const {
  const Impl& s = *impl_;
  return s.cost.capacity() * sizeof(double) + s.gr.capacity() * sizeof(GR) +
         s.queue.memory_bytes() + s.touched.capacity() * sizeof(std::uint32_t) +
         s.scratch.capacity() * sizeof(std::int32_t);
}

}  // namespace dsp
