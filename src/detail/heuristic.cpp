// The start region's Dijkstra, the drops of h that k_m absorbs, and the crossing bound's build
// and drop (see heuristic.hpp for what the heuristic owns and its invariant).
#include "detail/heuristic.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <unordered_set>
#include <utility>

namespace dsp::detail {

void StartHeuristic::restart(const CostLayer& layer) {
  crossing_.deactivate();
  crossing_k_ = 0;
  crossing_tried_ = false;
  crossing_weakened_ = false;
  last_px_ = start_px_;
  last_py_ = start_py_;
  last_pz_ = start_pz_;
  escape_ = make_escape(layer, !lazy_);
  escape_pending_ = lazy_ && escape_.side == 0 && wants_region(layer);
  escape_dirty_ = false;
  island_ = island_enabled_ ? make_island(layer) : Island{};

  region_.clear();
  region_pending_ = graph_ != nullptr;
  region_wait_ = 0;
  if (!lazy_) {
    make_pending_region(layer);
    return;
  }
  if (graph_ != nullptr)
    region_wait_ =
        region_wait(graph_->built() ? graph_->solve_work() : RegionGraph::build_work(layer));
}

std::uint64_t StartHeuristic::region_wait(std::uint64_t w) {
  if (w <= kRegionAllowance)
    return 0;
  return static_cast<std::uint64_t>(kRegionFactor * static_cast<double>(w - kRegionAllowance));
}

void StartHeuristic::make_pending_region(const CostLayer& layer) {
  region_wait_ = 0;
  if (graph_ == nullptr) {
    region_pending_ = false;
    return;
  }
  if (!graph_->built()) {
    graph_->build(layer);
    build_s_ += graph_->build_seconds();
    if (lazy_) {
      region_wait_ = region_wait(graph_->solve_work());
      if (region_wait_ > 0)
        return;  // still pending: the Dijkstra waits for its own share of the search's work
    }
  }
  region_pending_ = false;
  region_.solve(*graph_, layer, start_px_, start_py_, start_pz_);
}

double StartHeuristic::solve_region(const CostLayer& layer) {
  if (graph_ == nullptr || !graph_->built()) {
    // No graph, or costs changed since it was made: the bound goes (h drops by at most its
    // largest value) until the search wants it again (build_pending_region makes the graph).
    const double drop = region_.active() ? region_.max_value() : 0.0;
    region_.clear();
    region_pending_ = graph_ != nullptr;
    return drop;
  }
  if (!region_.active()) {
    // Not solved yet in this search, or for a blocked start: h never held it. A graph made for
    // the current costs is solved now (h rises, before this plan's keys); a stale one waits for
    // a fresh search to make it (a repair does not raise h in the middle of its run:
    // raising it there broke a repair's result in the property tests, though it keeps every
    // queued key a lower bound; not understood yet).
    if (graph_->built())
      region_.solve(*graph_, layer, start_px_, start_py_, start_pz_);
    region_pending_ = !region_.active();
    return 0.0;
  }
  double drop = 0.0;
  if (region_.current(*graph_)) {
    if (region_.source_is(start_px_, start_py_, start_pz_))
      return 0.0;
    // h_s(v) <= h_s(s') + h_s'(v) (region_bound.hpp): the old bound at the new start.
    drop = region_.at(layer, start_px_, start_py_, start_pz_,
                      layer.code_at(start_px_, start_py_, start_pz_));
  } else {
    drop = region_.max_value();  // the graph changed: h may drop anywhere, by at most this
  }
  const double old_max = region_.max_value();
  region_.solve(*graph_, layer, start_px_, start_py_, start_pz_);
  // A blocked start has no region and no bound: h loses all of it (the old bound at a blocked
  // cell says nothing).
  return region_.active() ? drop : std::max(drop, old_max);
}

Island StartHeuristic::make_island(const CostLayer& layer) const {
  Island island;
  const CostParams& params = layer.params();
  if (!(params.unknown_cost > params.free_cost))
    return island;
  // I: the start and the light cells its legal moves reach through light cells (from a heavy
  // start too: a goal cell in unknown space beside a surveyed voxel).
  std::vector<Vertex> cells{start_v_};
  std::unordered_set<Vertex> seen(2 * kIslandCells);
  seen.insert(start_v_);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Vertex u = cells[i];
    Hood h;
    layer.gather(u, h);
    for (const Move& m : layer.moves()) {
      if (h.blocked & m.mask)
        continue;
      const Vertex v = CostLayer::neighbour(u, m);
      if (layer.heavy(v) || !seen.insert(v).second)
        continue;
      if (cells.size() == kIslandCells)
        return island;  // not an island: a large region of light cells
      cells.push_back(v);
    }
  }
  Cell lo{start_px_, start_py_, start_pz_}, hi = lo;
  for (const Vertex v : cells) {
    std::int32_t x, y, z;
    layer.decode(v, x, y, z);
    lo = Cell{std::min(lo.x, x), std::min(lo.y, y), std::min(lo.z, z)};
    hi = Cell{std::max(hi.x, x), std::max(hi.y, y), std::max(hi.z, z)};
  }
  std::sort(cells.begin(), cells.end());
  const double longest = layer.pad_z() == 0 ? std::sqrt(2.0) : std::sqrt(3.0);
  const double r = layer.nearest_light_cell(lo, hi, cells, &island.light);
  island.lo = lo;
  island.hi = hi;
  island.near = longest / 2;
  // No other light cell (r infinite): psi is octile(v, B) - m / 2, below the box's diagonal.
  island.reach = std::min(r, octile_distance(layer.px(), layer.py(), layer.pz())) - longest;
  island.active = island.reach > 0.0;
  const auto within = [&](std::int32_t a0, std::int32_t a1, std::int32_t n) {
    const double reach = std::min(r, static_cast<double>(n));
    return static_cast<std::uint64_t>(std::min<double>(n - 1, a1 + reach) -
                                      std::max<double>(0, a0 - reach) + 1);
  };
  island.ball = within(lo.x, hi.x, layer.px()) * within(lo.y, hi.y, layer.py()) *
                within(lo.z, hi.z, layer.pz());
  return island;
}

bool StartHeuristic::wants_region(const CostLayer& layer) const {
  const double cs = layer.cost_at(start_v_);
  return cs != kInf && cs > layer.params().free_cost;
}

void StartHeuristic::build_pending_escape(const CostLayer& layer) {
  escape_pending_ = false;
  escape_ = make_escape(layer, true);
}

Escape StartHeuristic::make_escape(const CostLayer& layer, bool region) const {
  const CostParams& params = layer.params();
  Escape e;
  e.cx = start_px_;
  e.cy = start_py_;
  e.cz = start_pz_;
  const double cs = layer.cost_at(start_v_);
  e.extra = cs == kInf ? 0.0 : 0.5 * (cs - params.free_cost);
  if (!region || cs == kInf || !(cs > params.free_cost))
    return e;
  const std::int32_t r = escape_radius(layer);
  const std::int32_t rz = layer.pad_z() == 0 ? 0 : r;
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
  const std::int32_t px = layer.px(), py = layer.py();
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
    const auto u = static_cast<Vertex>(static_cast<std::int64_t>(start_v_) + (lx - r) +
                                       static_cast<std::int64_t>(px) *
                                           ((ly - r) + static_cast<std::int64_t>(py) * (lz - rz)));
    Hood h;
    layer.gather(u, h);
    for (const Move& m : layer.moves()) {
      const double c = layer.edge(h, m);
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

double StartHeuristic::max_drop(const CostParams& params, const Escape& a, const Escape& b) {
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

void StartHeuristic::note_changes_near_start(const CostLayer& layer,
                                             const std::vector<Vertex>& changed) {
  const std::int32_t r = escape_radius(layer) + 1;
  for (const Vertex v : changed) {
    std::int32_t x, y, z;
    layer.decode(v, x, y, z);
    if (std::abs(x - start_px_) <= r && std::abs(y - start_py_) <= r &&
        std::abs(z - start_pz_) <= r) {
      escape_dirty_ = true;
      return;
    }
  }
}

double StartHeuristic::sync_start(const CostLayer& layer) {
  const CostParams& params = layer.params();
  double drop = 0.0;
  if (island_.active) {
    // Made for one start and one map (a light cell anywhere may lower R): only a search that
    // lives within one plan() uses it (set_island), so a sync forgets it, and h drops by at
    // most its largest term.
    drop = (params.unknown_cost - params.free_cost) * island_.reach;
    island_ = Island{};
  }
  if (last_px_ != start_px_ || last_py_ != start_py_ || last_pz_ != start_pz_) {
    // With the crossing bound, h_U drops by at most C_f octile(a, b) + w (K(a) - K(b))^+, and
    // the maximum of two heuristics by at most the larger of their drops.
    double extra = escape_.extra;
    if (crossing_.active()) {
      const std::uint32_t k_new = crossing_.cap(start_v_);
      if (crossing_k_ > k_new)
        extra = std::max(extra, crossing_weight(params) * (crossing_k_ - k_new));
      crossing_k_ = k_new;
    }
    drop = std::max(drop,
                    params.free_cost * octile_distance(last_px_ - start_px_, last_py_ - start_py_,
                                                       last_pz_ - start_pz_) +
                        extra);
    last_px_ = start_px_;
    last_py_ = start_py_;
    last_pz_ = start_pz_;
    escape_ = make_escape(layer, !lazy_);
    escape_pending_ = lazy_ && wants_region(layer);
  } else if (escape_dirty_) {
    Escape next = make_escape(layer, !lazy_);
    escape_pending_ = lazy_ && wants_region(layer);
    drop = std::max(drop, max_drop(params, escape_, next));
    escape_ = std::move(next);
  }
  escape_dirty_ = false;
  return std::max(drop, solve_region(layer));
}

std::size_t StartHeuristic::build_crossing(const CostLayer& layer, Vertex goal_v, bool enabled,
                                           std::size_t search_memory_limit) {
  crossing_weakened_ = false;
  crossing_tried_ = true;
  const CostParams& params = layer.params();
  if (!enabled || !(params.unknown_cost > params.free_cost))
    return 0;
  const std::size_t n = layer.box_size();
  if (search_memory_limit != 0 && n > search_memory_limit / 4)
    return 0;  // its byte per cell would crowd out the search
  if (n > kMaxCrossingBox)
    return 0;  // a byte per cell of the box: gigabytes for a mine whose box is mostly rock
  crossing_.build(
      n, goal_v, start_v_,
      [&](Vertex u, auto&& f) {
        Hood h;
        layer.gather(u, h);
        for (const Move& m : layer.moves()) {
          if (!(h.blocked & m.mask))
            f(CostLayer::neighbour(u, m));
        }
      },
      [&](Vertex v) { return layer.heavy(v); });
  crossing_k_ = crossing_.active() ? crossing_.cap(start_v_) : 0;
  return crossing_.visits();
}

double StartHeuristic::drop_crossing(const CostParams& params) {
  const double drop = crossing_.active() ? crossing_weight(params) * crossing_k_ : 0.0;
  crossing_.deactivate();
  crossing_k_ = 0;
  crossing_tried_ = false;
  crossing_weakened_ = false;
  return drop;
}

}  // namespace dsp::detail
