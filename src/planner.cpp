// The planner: D* Lite (Koenig & Likhachev 2002, the optimized version of Fig. 4) on the D*+
// cost model, wired from four parts:
//  - detail/cost_layer.hpp: C(v) as 16-bit codes in a padded box around the grid, the vertex
//    indexing and the moves;
//  - detail/heuristic.hpp: h (the start region and the crossing bound) and by how much it drops
//    when the start moves or costs near it change;
//  - detail/dstar_lite.hpp: the search itself (g, rhs, the queue, k_m), its repair after cost
//    changes and the path walk;
//  - detail/race.hpp: which searches answer a plan (the kept search's repair, a fresh backward
//    search, a forward search) in what turns, the path check and its retries.
// This file owns the grid, the start and goal, the orchestration of map updates and growth, and
// plan()'s checks of its input and its memory bound.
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
#include "detail/race.hpp"
#include "detail/region_bound.hpp"
#include "detail/search_state.hpp"

namespace dsp {
namespace {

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
  // The search memory bound holds within plan() only (see set_search_memory_limit).
  struct Bound {
    detail::SearchState& state;
    ~Bound() { state.set_memory_limit(0); }
  } bound{s.dstar.search()};
  s.dstar.search().set_memory_limit(s.options.search_memory_limit);
  try {
    return finish(detail::run_plan_search({s.dstar, s.spare, s.forward, s.last_fresh_work}, s.layer,
                                          s.options, stop, s.grid.geometry(), out));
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
