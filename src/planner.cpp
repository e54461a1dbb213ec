// The planner: D* Lite (Koenig & Likhachev 2002, the optimized version of Fig. 4) on the D*+
// cost model, wired from three parts:
//  - detail/cost_layer.hpp: C(v) as 16-bit codes in a padded box around the grid, the vertex
//    indexing and the moves;
//  - detail/heuristic.hpp: h (the start region and the crossing bound) and by how much it drops
//    when the start moves or costs near it change;
//  - detail/dstar_lite.hpp: the search itself (g, rhs, the queue, k_m), its repair after cost
//    changes and the path walk.
// This file owns the grid, the start and goal, the orchestration of map updates and growth, and
// plan() with its attempts and the safety-net restart.
//
// Layout: the grid is a window in a padded box (the capacity), with at least one cell of padding
// on each side (x and y; z too in 3D), so that neighbours are found by adding a constant offset
// to a 64-bit vertex index (detail/vertex.hpp), with no bounds checks: the padding has cost
// +infinity, which makes every move into or across it illegal.
//
// Memory: per cell of the box the planner keeps a 16-bit cost code (C(v) is a function of the
// cell's state and its squared distance to the nearest obstacle, a small set of values looked up
// in a table), plus the 1-byte state of the grid copy, in blocks allocated where the map is known
// (include/dsp/block_array.hpp), and per search a page table committed where it is written.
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
#include <new>
#include <utility>

#include "detail/cost_layer.hpp"
#include "detail/dstar_lite.hpp"
#include "detail/obstacle_distance.hpp"
#include "detail/region_bound.hpp"
#include "detail/search_state.hpp"

namespace dsp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A CellState holds one of its three values (bindings or casts could store any byte).
bool valid_state(CellState s) {
  return static_cast<std::uint8_t>(s) <= static_cast<std::uint8_t>(CellState::occupied);
}

bool all_states_valid(const OccupancyGrid& grid) {
  return grid.states_valid();
}

}  // namespace

struct Planner::Impl {
  bool has_map = false;
  OccupancyGrid grid;
  detail::CostLayer layer;           // C(v) of `grid`, in the padded box
  detail::RegionGraph region_graph;  // the layer's regions and doors: the heuristic's region bound
  detail::DStarLite dstar;           // the search, its heuristic and k_m
  /// The fresh search that plan() races against a repair; between plans it holds only its page
  /// table.
  detail::DStarLite spare;
  /// The forward search that plan() races against the backward ones (from the goal: D* Lite with
  /// start and goal swapped); released after each plan, or moved into the winner's forward bound.
  detail::DStarLite forward;
  std::uint64_t last_fresh_work = 0;  // DStarLite::work() of the last fresh search that finished
  std::optional<Cell> start, goal;
  detail::SearchOptions options;  // kept across the reset after an allocation failure

  /// Points the searches at this planner's region graph (after a copy they point at the
  /// original's).
  void bind() {
    // The backward searches only: a forward search's result becomes a forward bound (C* minus
    // its heuristic), which must outlive changes of the region graph (costs that rise keep it).
    for (detail::DStarLite* d : {&dstar, &spare})
      d->set_regions(options.use_region ? &region_graph : nullptr);
    forward.set_regions(nullptr);
  }

  /// The costs changed: the region graph is made again when a search next wants it. A forward
  /// bound goes with the old graph: its values are C* minus the forward search's heuristic,
  /// which held the old region bound.
  void rebuild_regions(const std::vector<detail::Vertex>& changed) {
    dstar.drop_bounds_for_change(layer, changed);
    region_graph.mark_stale();
  }

  void build(OccupancyGrid new_grid, const CostParams& new_params) {
    grid = std::move(new_grid);
    if (layer.build(grid, new_params))
      dstar.note_weakened();
    region_graph.mark_stale();  // made by the first search that wants it
    dstar.reset(layer.box_size());
    start.reset();
    goal.reset();
    has_map = true;
  }

  /// The search's start at cell c of the current layout.
  void place_start(const Cell& c) {
    const detail::Vertex v = layer.vertex(c);
    std::int32_t x, y, z;
    layer.decode(v, x, y, z);
    dstar.set_start(v, x, y, z);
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
      const CostParams params = layer.params();
      build(std::move(new_grid), params);
      return;
    }
    if (!dstar.fresh() && start)
      dstar.sync_start(layer);  // k_m is brought up to date while the start's coordinates are valid
    // The region bound goes now, by its largest value: its graph and its solution are in the
    // current layout, which a relayout or a moved window changes.
    dstar.drop_region();
    dstar.drop_crossing(layer);  // its vertex numbering and its cells change
    // The forward bound stays while the box keeps its layout (a window moving inside the box
    // keeps every cell's vertex) and no cost drops: costs that only rise keep it a consistent
    // lower bound (forward_bound.hpp). A relayout or a drop (a cell entering the window opens)
    // drops it below.

    // 1. Cells that leave the map lose their values (still in the old layout). Their costs need
    //    no clearing: the layer reads every cell outside its window as blocked.
    for (const detail::CellBox& b : difference(old_win, new_win)) {
      for_each_cell(b, [&](const Cell& c) {
        dstar.forget(layer.vertex(Cell{c.x + shift.x, c.y + shift.y, c.z + shift.z}));
      });
    }

    // 2. Place the new window in the box, reallocating it when it does not fit. `t` is how far
    //    the padded coordinates of the kept cells move.
    const std::int32_t new_size[3] = {ng.size_x, ng.size_y, ng.size_z};
    std::int32_t box[3] = {layer.px(), layer.py(), layer.pz()};
    std::int32_t org[3] = {layer.ox() + shift.x, layer.oy() + shift.y,
                           layer.oz() + shift.z};  // in the current box
    const int axes = layer.pad_z() == 0 ? 2 : 3;
    bool fits = true;
    for (int a = 0; a < axes; ++a)
      fits = fits && org[a] >= 1 && org[a] + new_size[a] + 1 <= box[a];
    if (fits) {
      layer.place_window(org[0], org[1], org[2], ng);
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
        if (GridGeometry::padded_box_fits(new_box[0], new_box[1], new_box[2]))
          break;  // else without the slack: a valid geometry's box (size + 2) fits
      }
      const Cell t{new_org[0] - org[0], new_org[1] - org[1], axes == 3 ? new_org[2] - org[2] : 0};
      // Kept cells keep their costs, g, rhs and queue entries; the search relabels its vertices
      // while the layer still has the old layout.
      const detail::Relayout to{new_box[0], new_box[1], new_box[2], t};
      dstar.drop_forward(/*relayout=*/true);  // its vertex numbering changes
      dstar.relayout(layer, to, layer.padded_box(*overlap, shift));
      layer.relayout(to, *overlap, shift);
      layer.place_window(new_org[0], new_org[1], axes == 3 ? new_org[2] : 0, ng);
    }

    // 3. The new grid; start and goal in its cell coordinates.
    const OccupancyGrid old_grid = std::exchange(grid, std::move(new_grid));
    if (goal) {
      const Cell g{goal->x - shift.x, goal->y - shift.y, goal->z - shift.z};
      if (ng.contains(g)) {
        goal = g;
        dstar.set_goal(layer.vertex(g));
      } else {
        goal.reset();
        dstar.invalidate();
      }
    }
    if (start) {
      const Cell c{start->x - shift.x, start->y - shift.y, start->z - shift.z};
      if (ng.contains(c)) {
        start = c;
        place_start(c);
      } else {
        start.reset();
        dstar.clear_start();
        dstar.invalidate();  // k_m cannot follow a start that left the map
      }
    }

    // 4. Costs: the new cells and the old ones within the risk radius of them, the strips along
    //    the sides that shrank (their risk from cells that left), and changed states.
    std::vector<detail::Region> regions;
    const std::int32_t r = layer.reach();  // the risk radius plus the robot's
    // The new cells' boxes are recomputed each on its own (below): merged with the rest into one
    // bounding box they would recompute the whole old map with them.
    const std::vector<detail::CellBox> added = difference(new_win, old_win);
    std::vector<detail::Region> growth;
    for (const detail::CellBox& b : added)
      growth.push_back(detail::Region{b, r});
    std::vector<detail::Vertex> seeds;
    for (const detail::CellBox& b : sides_that_shrank(new_win, old_win)) {
      regions.push_back(detail::Region{b, r});
      for_each_cell(b, [&](const Cell& c) { seeds.push_back(layer.vertex(c)); });
    }
    // Changed states of the kept cells.
    for_each_changed_cell(old_grid, grid, *overlap, shift,
                          [&](const Cell& c, CellState before, CellState after) {
                            regions.push_back(layer.region_of_change(c, before, after));
                          });
    // New cells next to the old map were padding (blocked) to the search: their moves to old
    // cells open. Only a new cell next to an old one the search has touched can get a finite
    // rhs (the others' neighbours all have g = infinity), and no move between two old cells
    // spans a new cell (the old window is a box), so those new cells are the repair's seeds:
    // found from the touched vertices, not from the seam's cells (millions for a map grown
    // into unknown space, Planner::grow_to_include).
    const std::int32_t pad_z = layer.pad_z();
    const detail::CellBox seam{Cell{old_win.lo.x - 1, old_win.lo.y - 1, old_win.lo.z - pad_z},
                               Cell{old_win.hi.x + 1, old_win.hi.y + 1, old_win.hi.z + pad_z}};
    bool opened = false;
    for (const detail::CellBox& b : added) {
      if (const std::optional<detail::CellBox> edge = intersect(b, seam)) {
        opened = true;
        const detail::Vertex lo = layer.vertex(edge->lo), hi = layer.vertex(edge->hi);
        Cell plo, phi;
        layer.decode(lo, plo.x, plo.y, plo.z);
        layer.decode(hi, phi.x, phi.y, phi.z);
        dstar.note_opened(layer, plo, phi);
      }
    }
    if (opened && !dstar.fresh()) {
      dstar.search().for_each_touched([&](detail::Vertex u) {
        const Cell c = layer.cell_of(u);
        if (!contains(old_win, c) ||
            (c.x > old_win.lo.x && c.x < old_win.hi.x && c.y > old_win.lo.y && c.y < old_win.hi.y &&
             (pad_z == 0 || (c.z > old_win.lo.z && c.z < old_win.hi.z))))
          return;  // not on the old window's boundary
        for (const detail::Move& m : layer.moves()) {
          const detail::Vertex w = detail::CostLayer::neighbour(u, m);
          const Cell n = layer.cell_of(w);
          if (contains(new_win, n) && !contains(old_win, n))
            seeds.push_back(w);
        }
      });
    }
    std::vector<detail::Vertex> changed;
    if (layer.recompute_regions(grid, regions, changed))
      dstar.note_weakened();
    for (const detail::Region& g : growth) {
      if (layer.recompute_regions(grid, {g}, changed))
        dstar.note_weakened();
    }
    if (layer.take_lowered() || opened)
      dstar.drop_forward();     // a cost dropped or cells opened: the bound may overestimate
    region_graph.mark_stale();  // (the bound itself went at the start: the layout may move)
    // A new cell more than one cell away from the old map has only new neighbours, all with
    // g = rhs = infinity: it stays consistent, and repairing it would cost time in proportion
    // to the new area for nothing. Only the seam between old and new cells is repaired.
    changed.erase(
        std::remove_if(changed.begin(), changed.end(),
                       [&](detail::Vertex v) { return !contains(seam, layer.cell_of(v)); }),
        changed.end());
    dstar.repair(layer, changed, seeds);
  }

  /// Calls f(c, before, after) for every cell c of `overlap` (cells of `after`, whose cell c is
  /// `before`'s cell c + shift) whose state differs. When the shift is a whole number of blocks,
  /// block by block: two uniform blocks of one state are skipped at once, so the work follows
  /// the blocks that are not uniform. Else row by row, rows compared at once.
  template <class F>
  static void for_each_changed_cell(const OccupancyGrid& before, const OccupancyGrid& after,
                                    const detail::CellBox& overlap, const Cell& shift, F&& f) {
    const BlockArray<CellState>& ba = after.blocks();
    const BlockArray<CellState>& bb = before.blocks();
    const std::int32_t wx = 1 << ba.bits_x(), wy = 1 << ba.bits_y(), wz = 1 << ba.bits_z();
    if (shift.x % wx == 0 && shift.y % wy == 0 && shift.z % wz == 0) {
      for (std::int32_t kz = overlap.lo.z / wz; kz <= overlap.hi.z / wz; ++kz) {
        for (std::int32_t ky = overlap.lo.y / wy; ky <= overlap.hi.y / wy; ++ky) {
          for (std::int32_t kx = overlap.lo.x / wx; kx <= overlap.hi.x / wx; ++kx) {
            const std::size_t a = ba.block_index(kx, ky, kz);
            const std::size_t b =
                bb.block_index(kx + shift.x / wx, ky + shift.y / wy, kz + shift.z / wz);
            const CellState* da = ba.block_data(a);
            const CellState* db = bb.block_data(b);
            if (ba.uniform(a) && bb.uniform(b) && da[0] == db[0])
              continue;
            // Most non-uniform blocks of a new message are unchanged: one compare of the whole
            // block (its cells beyond the box too, so "equal" is conclusive and "different" is
            // checked cell by cell below).
            if (std::memcmp(da, db, ba.block_cells() * sizeof(CellState)) == 0)
              continue;
            for (std::int32_t z = std::max(overlap.lo.z, kz * wz);
                 z <= std::min(overlap.hi.z, kz * wz + wz - 1); ++z) {
              for (std::int32_t y = std::max(overlap.lo.y, ky * wy);
                   y <= std::min(overlap.hi.y, ky * wy + wy - 1); ++y) {
                for (std::int32_t x = std::max(overlap.lo.x, kx * wx);
                     x <= std::min(overlap.hi.x, kx * wx + wx - 1); ++x) {
                  const std::size_t o = ba.offset_of(x, y, z);  // the same in both
                  if (da[o] != db[o])
                    f(Cell{x, y, z}, db[o], da[o]);
                }
              }
            }
          }
        }
      }
      return;
    }
    const auto run = overlap.hi.x - overlap.lo.x + 1;
    std::vector<CellState> ra(static_cast<std::size_t>(run)), rb(static_cast<std::size_t>(run));
    for (std::int32_t z = overlap.lo.z; z <= overlap.hi.z; ++z) {
      for (std::int32_t y = overlap.lo.y; y <= overlap.hi.y; ++y) {
        after.read_row(overlap.lo.x, y, z, run, ra.data());
        before.read_row(overlap.lo.x + shift.x, y + shift.y, z + shift.z, run, rb.data());
        if (ra == rb)
          continue;
        for (std::int32_t i = 0; i < run; ++i) {
          if (ra[static_cast<std::size_t>(i)] != rb[static_cast<std::size_t>(i)])
            f(Cell{overlap.lo.x + i, y, z}, rb[static_cast<std::size_t>(i)],
              ra[static_cast<std::size_t>(i)]);
        }
      }
    }
  }

  static bool contains(const detail::CellBox& b, const Cell& c) {
    return c.x >= b.lo.x && c.y >= b.lo.y && c.z >= b.lo.z && c.x <= b.hi.x && c.y <= b.hi.y &&
           c.z <= b.hi.z;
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
  if (params.validate(grid.geometry()) != Status::ok || !grid.geometry().valid() ||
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
    const detail::SearchOptions options = impl_->options;
    *impl_ = Impl{};  // releases everything: no half-built map is left behind
    impl_->options = options;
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
  // Per block of the grid and of the box a 4-byte table entry; the page tables of the three
  // search states (the backward search, the fresh one raced against a repair and the forward
  // one): 8 bytes per 64 cells of the box when small, else only a bit per 4 kB of table (their
  // written parts and pages follow the vertices a search touches: detail/page_table.hpp).
  const std::uint64_t block =
      g.is_2d() ? std::uint64_t{1} << (2 * kBlockBits2d) : std::uint64_t{1} << (3 * kBlockBits3d);
  constexpr std::uint64_t page = detail::SearchState::kPageSize;
  return (static_cast<std::uint64_t>(g.cell_count()) + box) / block * 4 + 8 +
         3 * detail::PageTable::bytes_when_made((box + page - 1) / page);
}

std::uint64_t Planner::memory_estimate(const OccupancyGrid& grid, const CostParams& params) {
  const GridGeometry& g = grid.geometry();
  if (!g.valid() || params.validate() != Status::ok)
    return 0;
  return memory_estimate(g) + grid.memory_bytes() +
         detail::CostLayer::block_bytes_estimate(grid, params);
}

Status Planner::set_goal(const Cell& goal) {
  Impl& s = *impl_;
  if (!s.has_map)
    return Status::no_map;
  if (!s.grid.geometry().contains(goal))
    return Status::goal_out_of_map;
  s.goal = goal;
  s.dstar.set_goal(s.layer.vertex(goal));
  s.dstar.invalidate();
  return Status::ok;
}

Status Planner::set_start(const Cell& start) {
  Impl& s = *impl_;
  if (!s.has_map)
    return Status::no_map;
  if (!s.grid.geometry().contains(start))
    return Status::start_out_of_map;
  s.start = start;
  s.place_start(start);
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
  s.bind();
  return guarded([&] {
    std::vector<detail::Region> regions;
    for (const CellUpdate& u : updates) {
      const CellState old = s.grid.at(u.cell);
      if (old == u.state)
        continue;
      s.grid.set(u.cell, u.state);
      regions.push_back(s.layer.region_of_change(u.cell, old, u.state));
    }
    std::vector<detail::Vertex> changed;
    if (s.layer.recompute_regions(s.grid, regions, changed))
      s.dstar.note_weakened();
    if (s.layer.take_lowered())
      s.dstar.drop_forward();  // a cost dropped: the forward bound may overestimate
    if (!changed.empty())
      s.rebuild_regions(changed);
    s.dstar.repair(s.layer, changed, {});
  });
}

Status Planner::update_map(OccupancyGrid grid) {
  Impl& s = *impl_;
  if (!s.has_map)
    return Status::no_map;
  const GridGeometry& ng = grid.geometry();
  if (!ng.valid() || grid.size() != ng.cell_count() || !all_states_valid(grid))
    return Status::invalid_parameters;
  const std::optional<Cell> shift = cell_offset(s.grid.geometry(), ng);
  if (!shift)
    return Status::map_mismatch;
  s.bind();
  return guarded([&] { s.resize(std::move(grid), *shift); });
}

Status Planner::grow_to_include(std::span<const Point> points) {
  Impl& s = *impl_;
  if (!s.has_map)
    return Status::no_map;
  const std::optional<GridGeometry> bigger = grown_geometry(s.grid.geometry(), points);
  if (!bigger)
    return Status::invalid_parameters;
  if (*bigger == s.grid.geometry())
    return Status::ok;
  s.bind();
  return guarded([&] {
    OccupancyGrid grown = s.grid.grown(*bigger);
    const std::optional<Cell> shift = cell_offset(s.grid.geometry(), *bigger);
    s.resize(std::move(grown), *shift);
  });
}

PlanResult Planner::plan(const StopCondition& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& s = *impl_;
  PlanResult out;
  s.dstar.stats() = SearchStats{};
  auto finish = [&](Status st) {
    out.status = st;
    out.stats = s.dstar.stats();
    out.stats.bound_bytes = s.region_graph.memory_bytes();
    out.stats.elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };
  if (!s.has_map)
    return finish(Status::no_map);
  s.bind();
  if (!s.goal)
    return finish(Status::no_goal);
  if (!s.start)
    return finish(Status::no_start);
  // Code 0 on a cell that is not occupied: the robot's radius blocks it.
  if (s.layer.code(s.dstar.start_v()) == 0)
    return finish(s.grid.at(*s.start) == CellState::occupied ? Status::start_occupied
                                                             : Status::start_in_clearance);
  if (s.layer.code(s.dstar.goal_v()) == 0)
    return finish(s.grid.at(*s.goal) == CellState::occupied ? Status::goal_occupied
                                                            : Status::goal_in_clearance);
  using RunEnd = detail::DStarLite::RunEnd;
  // Three searches can answer a plan (detail/forward_bound.hpp says why):
  //  - the repair of the kept search (a replan), D* Lite from the goal;
  //  - a fresh backward search from the goal (the first plan's own search, or the spare);
  //  - a forward search from the start (D* Lite with start and goal swapped: an A* towards the
  //    goal). It cannot answer alone, since later repairs need the backward search's state, but
  //    when it finishes first its exact costs become the backward search's forward bound, with
  //    which the backward search expands little more than the path.
  // A first plan runs its backward search alone for first_alone expansions (most plans end
  // there: the forward search would only double them), then the forward search joins. A repair
  // runs alone until it has done alone_factor times the work W of the last fresh search of this
  // planner (most repairs end there and pay nothing), then the fresh backward search and the
  // forward search join. Racers take turns of `turn` expansions, the one that has done the
  // least work so far (DStarLite::work(); the forward search's divided by forward_weight, or
  // the backward searches' when the goal lies in unknown space: choose_shares) going next, so a
  // plan costs at most its alone part plus a few times the work of the cheapest: when the
  // favoured search wins, (1 + racers / weight) times its own work. The safety net (a repair
  // past twice the vertex slots it holds, which D* Lite never needs) abandons the repair. The turn,
  // the first plan's alone part and the repair's alone factor are RaceOptions (planner.hpp), their
  // defaults measured (BENCHMARKS.md). The factor: 1x and 2x doubled the median replan near the
  // robot on geb079 and Warframe Simple (repairs of about a fresh search's work that the race then
  // doubled); 4x kept those medians.
  const RaceOptions& race_options = s.options.race;
  const std::uint64_t turn = race_options.turn_expansions;
  const std::uint64_t first_alone = race_options.first_alone_expansions;
  // A repair after a cost drop runs alone for at least this many expansions (see `race`): 65,536
  // with the default first_alone_expansions, about 50 ms.
  const std::uint64_t duo_alone_floor = 32 * first_alone;
  const std::uint64_t alone_factor = race_options.repair_alone_factor;
  const std::uint64_t forward_weight = race_options.forward_weight;
  const auto as_status = [](RunEnd e) {
    return e == RunEnd::finished ? Status::ok : Status::interrupted;
  };
  // The forward search has no crossing bound (that bound is the backward search's, for its goal).
  detail::SearchOptions forward_options = s.options;
  forward_options.use_crossing = false;
  // Whoever loses is released; its counts join the winner's.
  struct Release {
    Impl& s;
    ~Release() {
      for (detail::DStarLite* d : {&s.spare, &s.forward}) {
        SearchStats& w = s.dstar.stats();
        const SearchStats& l = d->stats();
        w.expansions += l.expansions;
        w.queue_updates += l.queue_updates;
        w.crossing_visits += l.crossing_visits;
        w.bound_build_s += l.bound_build_s;
        w.bound_settled += l.bound_settled;
        w.safety_restarts += l.safety_restarts;
        d->stats() = SearchStats{};
        d->release();
      }
    }
  };
  // `d` made a fresh search from the planner's start (forward: from its goal) with memory `limit`.
  const auto begin_fresh = [&](detail::DStarLite& d, bool forward, std::size_t limit) {
    if (d.search().capacity() != s.dstar.search().capacity())
      d.reset(s.layer.box_size());
    d.stats() = SearchStats{};
    d.search().set_memory_limit(limit);
    const detail::Vertex from = forward ? s.dstar.goal_v() : s.dstar.start_v();
    std::int32_t x, y, z;
    s.layer.decode(from, x, y, z);
    d.set_start(from, x, y, z);
    d.set_goal(forward ? s.dstar.start_v() : s.dstar.goal_v());
    d.set_lazy_escape(!forward);  // the bound needs the forward search's final h from the start
    d.set_island(forward);        // a fresh search each plan, from the goal (heuristic.hpp)
    d.initialise(s.layer);
  };
  // The forward search finished first: no path (it expanded everything the start reaches), or
  // C* and the bound that `backward` gets and then finishes with.
  const auto adopt_forward = [&](detail::DStarLite& backward) -> Status {
    ++backward.stats().forward_wins;
    if (s.forward.search().g(s.forward.start_v()) == kInf)
      return Status::no_path;
    backward.install_forward(std::move(s.forward));
    return as_status(backward.compute_shortest_path(s.layer, s.options, stop));
  };
  // The memory bound shared between the kept search and `racers` others: each gets an equal part
  // of what the kept search leaves (returned; the kept search's own bound is lowered to its use
  // plus that part).
  const auto extra_limit = [&](std::size_t racers) -> std::size_t {
    if (s.options.search_memory_limit == 0)
      return 0;
    const std::size_t used = s.dstar.search().memory_bytes();
    const std::size_t part =
        used < s.options.search_memory_limit
            ? std::max<std::size_t>(1, (s.options.search_memory_limit - used) / (racers + 1))
            : 1;
    s.dstar.search().set_memory_limit(used + part);
    return part;
  };
  // The racers' shares once the forward search has begun: a backward search's work counts
  // times `backward_share`, the forward search's times `forward_share`, and the one with the
  // least goes next. Each search pays first the costs near its own root: the backward search
  // those near the goal, the forward one those near the start (forward_bound.hpp). The forward
  // search gets forward_weight times the work, unless the goal is behind unknown space and the
  // start is not: the goal's cell costs at least C_u, or leaving the goal's start region does
  // (the forward search's E, StartHeuristic::heuristic_at). There the forward search would
  // first expand every known cell cheaper than the crossing while the backward search crosses
  // first, so the backward searches get the larger share. Unless the crossing is long: with the
  // island bound (heuristic.hpp) the forward search floods at most the light cells, the
  // backward one the unknown cells around the goal up to the crossing's length. (Comparing the
  // two regions' E for any cost moved as many shipped-map plans the wrong way as the right
  // one; favouring the forward search whenever it has the island bound tripled plans to goals
  // just past the frontier, and favouring the backward one sextupled the stream's replans to a
  // goal 450 m into unknown space: BENCHMARKS.md.)
  std::uint64_t backward_share = forward_weight, forward_share = 1;
  const auto choose_shares = [&] {
    const double unknown = s.layer.params().unknown_cost;
    // Leaving the goal's region (the forward search's start region) costs at least an unknown
    // cell more than a free path would, and leaving the start's does not.
    const auto behind = [&](const detail::DStarLite& d) {
      return s.layer.cost_at(d.start_v()) >= unknown || d.heuristic().escape().extra >= unknown;
    };
    // A long crossing (the island bound's ball around the goal, which the backward search
    // floods, holds more cells than every light cell of the map, which the forward one floods
    // at most) is the forward search's.
    const detail::Island& island = s.forward.heuristic().island();
    const bool long_crossing = island.active && island.ball > island.light;
    const bool goal_behind = behind(s.forward) && !behind(s.dstar) && !long_crossing;
    backward_share = goal_behind ? 1 : forward_weight;
    forward_share = goal_behind ? forward_weight : 1;
    // A backward search with the region bound (the forward search has none: its result must
    // outlive the bound's graph) takes equal turns: on the 0.2 m mines it alone expanded
    // 0.5-1.8 M vertices where the forward search, given three times its share, won with
    // 2.2-7.1 M in all (docs/design/search.md).
    if (s.dstar.heuristic().region_bound().active()) {
      backward_share = 1;
      forward_share = 1;
    }
  };
  // A first plan: the backward search, raced by the forward search after first_alone expansions.
  std::uint64_t forward_work = 0;  // the forward search's work in a first plan
  const auto first_plan = [&]() -> Status {
    if (!race_options.forward_search)
      return as_status(s.dstar.compute_shortest_path(s.layer, s.options, stop));
    RunEnd e = RunEnd::budget;
    if (first_alone > 0) {
      e = s.dstar.compute_shortest_path(s.layer, s.options, stop, false, false, first_alone);
      if (e != RunEnd::budget)
        return as_status(e);
    }
    Release release{s};
    bool forward_alive = true;
    try {
      begin_fresh(s.forward, true, extra_limit(1));
      choose_shares();
    } catch (const std::bad_alloc&) {
      forward_alive = false;
    }
    while (true) {
      if (!forward_alive || s.dstar.work() * backward_share <= s.forward.work() * forward_share) {
        e = s.dstar.compute_shortest_path(s.layer, s.options, stop, false, false,
                                          forward_alive ? turn : 0);
        if (e != RunEnd::budget)
          return as_status(e);
        continue;
      }
      try {
        const RunEnd f =
            s.forward.compute_shortest_path(s.layer, forward_options, stop, false, false, turn);
        forward_work = s.forward.work();
        if (f == RunEnd::stopped)
          return Status::interrupted;
        if (f == RunEnd::finished) {
          const Status st = adopt_forward(s.dstar);
          if (st == Status::no_path)
            s.dstar.invalidate();  // its own search did not finish: the next plan starts afresh
          return st;
        }
      } catch (const std::bad_alloc&) {
        forward_alive = false;  // no room for it: the backward search goes on alone
        s.forward.release();
      }
    }
  };
  // The repair to its end, with the safety net (no other search beside it).
  const auto repair_alone = [&] {
    return as_status(s.dstar.compute_shortest_path(s.layer, s.options, stop, false, true));
  };
  // A replan: the repair, raced by a fresh backward search and the forward search.
  const auto race = [&]() -> Status {
    // A repair that lost its forward bound to this change searches with the octile heuristic
    // alone, like the fresh search the bound had saved. After a cost drop (a hole in a wall,
    // unknown cells seen free) it runs alone for a quarter of the last fresh search's work (at
    // least duo_alone_floor expansions: most repairs end within that, and a race would only
    // multiply them), then the forward search alone joins it (`duo`): the repair's state is
    // mostly still right, and what it lacks is the heuristic, which the forward search's bound
    // gives back. On the 0.2 m mine's map messages the repairs went from 2.92 M and 3.19 M
    // expansions to 2.14 M and 1.74 M (BENCHMARKS.md); a fresh backward racer beside them only
    // took turns from the forward search. After the box grew (its cells opened all along the
    // seam) all three race from the first turn. Else the repair runs alone for alone_factor
    // times the last fresh search's work.
    using LostForward = detail::DStarLite::LostForward;
    const LostForward lost = s.dstar.take_lost_forward();
    const bool duo = lost == LostForward::cost_drop && race_options.forward_search;
    const std::uint64_t alone =
        lost == LostForward::relayout ? 0
        : duo ? std::max<std::uint64_t>(duo_alone_floor, s.last_fresh_work / 4)
              : alone_factor * s.last_fresh_work;
    RunEnd e = RunEnd::budget;
    do {
      e = s.dstar.compute_shortest_path(s.layer, s.options, stop, false, true, turn);
    } while (e == RunEnd::budget && s.dstar.work() < alone);
    if (e == RunEnd::finished || e == RunEnd::stopped)
      return as_status(e);
    bool repair_alive = e == RunEnd::budget;
    if (!repair_alive)
      ++s.dstar.stats().safety_restarts;
    if (repair_alive && s.options.search_memory_limit != 0 &&
        s.dstar.search().memory_bytes() + (std::size_t{1} << 20) > s.options.search_memory_limit)
      return repair_alone();
    Release release{s};
    bool spare_alive = true, forward_alive = race_options.forward_search;
    const std::size_t limit = extra_limit(forward_alive ? 2 : 1);
    // The fresh backward search: at once, or in a duo only if the repair runs away.
    const auto start_spare = [&] {
      try {
        begin_fresh(s.spare, false, limit);
        spare_alive = true;
      } catch (const std::bad_alloc&) {
        spare_alive = false;
      }
    };
    if (duo && repair_alive)
      spare_alive = false;
    else
      start_spare();
    try {
      if (forward_alive) {
        begin_fresh(s.forward, true, limit);
        choose_shares();
      }
    } catch (const std::bad_alloc&) {
      forward_alive = false;
    }
    // The fresh backward search won (possibly with the forward bound): it replaces the repair.
    const auto fresh_won = [&] {
      std::swap(s.dstar, s.spare);
      s.last_fresh_work = s.dstar.work() + s.forward.work();
      if (repair_alive)
        ++s.dstar.stats().fresh_wins;
      return Status::ok;
    };
    while (true) {
      if (!spare_alive && !forward_alive) {
        if (!repair_alive)
          throw std::bad_alloc();  // the repair ran away and no fresh search found room
        return repair_alone();
      }
      // The racer with the least work so far, counted with its share, goes next.
      enum { kRepair, kSpare, kForward } next = kRepair;
      std::uint64_t least = repair_alive ? s.dstar.work() * backward_share : ~std::uint64_t{0};
      if (spare_alive && s.spare.work() * backward_share < least) {
        next = kSpare;
        least = s.spare.work() * backward_share;
      }
      if (forward_alive && s.forward.work() * forward_share < least)
        next = kForward;
      if (next == kRepair) {
        const RunEnd r = s.dstar.compute_shortest_path(s.layer, s.options, stop, false, true, turn);
        if (r == RunEnd::finished)
          return Status::ok;
        if (r == RunEnd::stopped)
          return Status::interrupted;
        if (r == RunEnd::safety_net) {
          ++s.dstar.stats().safety_restarts;
          repair_alive = false;
          if (duo)
            start_spare();
        }
        continue;
      }
      try {
        if (next == kSpare) {
          const RunEnd f =
              s.spare.compute_shortest_path(s.layer, s.options, stop, false, false, turn);
          if (f == RunEnd::finished)
            return fresh_won();
          if (f == RunEnd::stopped) {
            if (!repair_alive)
              s.dstar.invalidate();  // the repair ran away: start afresh next time
            return Status::interrupted;
          }
          continue;
        }
        const RunEnd f =
            s.forward.compute_shortest_path(s.layer, forward_options, stop, false, false, turn);
        if (f == RunEnd::stopped) {
          if (!repair_alive)
            s.dstar.invalidate();
          return Status::interrupted;
        }
        if (f == RunEnd::finished) {
          if (s.forward.search().g(s.forward.start_v()) == kInf) {
            ++s.dstar.stats().forward_wins;
            s.dstar.invalidate();  // no path, proved by the forward search
            return Status::no_path;
          }
          if (!spare_alive) {
            // The bound goes to the repair (it holds for the current costs and start).
            const Status st = adopt_forward(s.dstar);
            if (st == Status::ok)
              s.last_fresh_work = s.dstar.work();
            return st;
          }
          const std::uint64_t racer_work = s.forward.work();
          const Status st = adopt_forward(s.spare);
          if (st != Status::ok)
            return st;
          std::swap(s.dstar, s.spare);
          s.last_fresh_work = s.dstar.work() + racer_work;
          if (repair_alive)
            ++s.dstar.stats().fresh_wins;
          return Status::ok;
        }
      } catch (const std::bad_alloc&) {
        // No room for this fresh search: the others go on.
        if (next == kSpare) {
          spare_alive = false;
          s.spare.release();
        } else {
          forward_alive = false;
          s.forward.release();
        }
      }
    }
  };
  // One pass normally. If the path check fails (rounding left a tie between the start's key and
  // a stale vertex on the greedy walk), expand the ties; as a last resort search afresh (a fresh
  // search has no stale values).
  const auto search = [&]() -> Status {
    if (!s.dstar.fresh())
      s.dstar.sync_start(s.layer);  // may make it fresh (h dropped without bound)
    const bool repairing = !s.dstar.fresh();
    if (s.dstar.fresh())
      s.dstar.initialise(s.layer);
    else
      s.dstar.begin_plan();
    for (int attempt = 0; attempt < 3; ++attempt) {
      if (attempt > 0)
        ++s.dstar.stats().repairs;
      if (attempt == 2)
        s.dstar.initialise(s.layer);
      Status st = Status::ok;
      if (attempt == 0 && repairing) {
        st = race();
      } else if (attempt == 0) {
        st = first_plan();
        if (st == Status::ok || st == Status::no_path)
          s.last_fresh_work = s.dstar.work() + forward_work;
      } else {
        st = as_status(
            s.dstar.compute_shortest_path(s.layer, s.options, stop, /*expand_ties=*/attempt == 1));
        if (attempt == 2)
          s.last_fresh_work = s.dstar.work();
      }
      if (st != Status::ok)
        return st;
      if (s.dstar.search().g(s.dstar.start_v()) == kInf)
        return Status::no_path;
      if (s.dstar.extract_path(s.layer, s.grid.geometry(), out))
        return Status::ok;
    }
    return Status::no_path;
  };
  // The search memory bound holds within plan() only (see set_search_memory_limit).
  struct Bound {
    detail::SearchState& state;
    ~Bound() { state.set_memory_limit(0); }
  } bound{s.dstar.search()};
  s.dstar.search().set_memory_limit(s.options.search_memory_limit);
  try {
    return finish(search());
  } catch (const std::bad_alloc&) {
    // The queue or the path could not grow: the search state may be half updated, so the next
    // plan() starts afresh. The map is kept.
    s.dstar.invalidate();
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
  return impl_->layer.params();
}
std::optional<Cell> Planner::start() const {
  return impl_->start;
}
std::optional<Cell> Planner::goal() const {
  return impl_->goal;
}

double Planner::cell_cost(const Cell& c) const {
  return impl_->layer.cost_at(impl_->layer.vertex(c));
}

void Planner::set_crossing_bound(bool on, std::uint64_t after_expansions) {
  impl_->options.use_crossing = on;
  impl_->options.crossing_trigger = after_expansions;
}
bool Planner::crossing_bound() const {
  return impl_->options.use_crossing;
}

void Planner::set_region_bound(bool on) {
  Impl& s = *impl_;
  if (on == s.options.use_region)
    return;
  s.options.use_region = on;
  s.dstar.invalidate();  // its keys hold the old heuristic
}
bool Planner::region_bound() const {
  return impl_->options.use_region;
}

void Planner::set_search_memory_limit(std::size_t bytes) {
  impl_->options.search_memory_limit = bytes;
}
std::size_t Planner::search_memory_limit() const {
  return impl_->options.search_memory_limit;
}

Status Planner::set_race_options(const RaceOptions& options) {
  if (options.validate() != Status::ok)
    return Status::invalid_parameters;
  impl_->options.race = options;
  return Status::ok;
}
const RaceOptions& Planner::race_options() const {
  return impl_->options.race;
}

std::size_t Planner::memory_bytes() const {
  const Impl& s = *impl_;
  return s.layer.memory_bytes() + s.region_graph.memory_bytes() + s.dstar.memory_bytes() +
         s.spare.memory_bytes() + s.forward.memory_bytes();
}

}  // namespace dsp
