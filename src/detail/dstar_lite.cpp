// D* Lite's loop, its repair after cost changes and the path walk (see dstar_lite.hpp for what
// the search owns and its invariant). The inner loop's gather, edge and neighbour are inline in
// cost_layer.hpp and the heuristic in heuristic.hpp, so that they inline here.
#include "detail/dstar_lite.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dsp::detail {

void DStarLite::initialise(const CostLayer& layer) {
  search_.clear();
  run_expansions_ = 0;
  run_work_ = 0;
  km_ = 0.0;
  h_.restart(layer);
  fresh_run_ = true;
  stats_.bound_build_s += h_.take_build_seconds();
  forward_.release();
  update_vertex(layer, goal_v_, Values{kInf, 0.0});
  fresh_ = false;
}

DStarLite::RunEnd DStarLite::compute_shortest_path(const CostLayer& layer,
                                                   const SearchOptions& options,
                                                   const StopCondition& stop, bool expand_ties,
                                                   bool safety_net, std::uint64_t budget) {
  if (layer.pad_z() == 0)
    return run<2>(layer, options, stop, expand_ties, safety_net, budget);
  return run<3>(layer, options, stop, expand_ties, safety_net, budget);
}

template <int D>
void DStarLite::lower_neighbours(const CostLayer& layer, Vertex u, double gu, std::int32_t ux,
                                 std::int32_t uy, std::int32_t uz) {
  using S = Stencil<D>;
  Hood h;
  layer.gather_at<D>(ux, uy, uz, h);
  // The neighbours' values first, row by row (a row shares its page): an update below touches
  // only its own vertex's values, so these stay current, and their loads (a queued vertex's are
  // in its queue entry, anywhere in the queue) do not wait for one another.
  RowValues nv[S::kCells / 3];
#pragma GCC unroll 9
  for (int r = 0; r < S::kCells / 3; ++r)
    search_.row_values(CostLayer::neighbour(u, layer.hood_offset(3 * r + 1)), nv[r]);
  const double hc = h.c[S::kCentre];
#pragma GCC unroll 27
  for (int k = 0; k < S::kCells; ++k) {
    if (k == S::kCentre || (h.blocked & S::kMask[k]) != 0)
      continue;
    const double c = S::kStep[k] * (hc + h.c[k]) * 0.5;  // CostLayer::edge
    Values sx{nv[k / 3].g[k % 3], nv[k / 3].rhs[k % 3]};
    // Lowered only by more than rounding (2^-40 of the value): two paths of equal cost
    // summed in different orders differ by a few ulps, and lowering by them re-expands the
    // vertex and everything resting on it (the stress campaign saw repairs expand 2.3 times
    // the vertices they touched on depot.yaml). rhs then stays within 2^-40 of the least
    // successor value, the cost within far less than the 1e-9 checked.
    if (c + gu < sx.rhs && (sx.rhs == kInf || sx.rhs - (c + gu) > kLowerTolerance * sx.rhs)) {
      const Vertex s = CostLayer::neighbour(u, layer.hood_offset(k));
      if (s == goal_v_)
        continue;  // rhs(goal) = 0
      sx.rhs = c + gu;
      update_vertex_at(layer, s, sx, ux + S::dx(k), uy + S::dy(k), uz + S::dz(k));
    }
  }
}

template <int D>
DStarLite::RunEnd DStarLite::run(const CostLayer& layer, const SearchOptions& options,
                                 const StopCondition& stop, bool expand_ties, bool safety_net,
                                 std::uint64_t budget) {
  std::uint64_t iterations = 0;
  const std::uint64_t first_expansion = stats_.expansions;
  const std::uint64_t crossing_next = options.crossing_trigger;  // expansions before building it
  const Vertex start_v = h_.start_v();
  const std::vector<Move>& moves = layer.moves();
  // The start's key, recomputed only when the start's values change (h, k_m and the forward
  // bound are fixed within a run, but for the crossing bound's construction, which resets it).
  Values ks_of{std::numeric_limits<double>::quiet_NaN(), 0.0};  // NaN: not computed yet
  Key ks;
  while (!search_.empty()) {
    const Key top = search_.top_key();
    const Values sv = search_.values(start_v);
    if (!(sv.g == ks_of.g && sv.rhs == ks_of.rhs)) {
      ks = calculate_key_at(layer, start_v, sv, h_.start_x(), h_.start_y(), h_.start_z());
      ks_of = sv;
    }
    const bool below = expand_ties ? top.k1 <= ks.k1 + 1e-9 * std::max(1.0, std::abs(ks.k1))
                                   : search_.before(top, ks);
    if (!below && sv.rhs == sv.g)
      break;
    if (stop && (iterations++ & 255u) == 0 && stop())
      return RunEnd::stopped;
    if (budget != 0 && stats_.expansions - first_expansion >= budget)
      return RunEnd::budget;
    if (safety_net && run_expansions_ > 2 * search_.slots() + 1024)
      return RunEnd::safety_net;
    if (h_.escape_pending() && run_expansions_ >= StartHeuristic::escape_trigger(layer))
      h_.build_pending_escape(layer);  // h rises: queued keys stay lower bounds
    if (h_.region_pending() && run_expansions_ >= StartHeuristic::escape_trigger(layer) &&
        fresh_run_) {
      h_.build_pending_region(layer);  // likewise (h(start) stays 0)
      stats_.bound_build_s += h_.take_build_seconds();
      stats_.bound_settled += h_.region_bound().settled();
      // No door path joins the start and the goal: no path, proved without a flood. The state
      // stays a valid partial search (every key a lower bound), as after an interruption.
      if (h_.goal_unreachable(layer, goal_v_))
        return RunEnd::finished;
    }
    if (!h_.crossing_tried() && run_expansions_ >= crossing_next) {
      stats_.crossing_visits +=
          h_.build_crossing(layer, goal_v_, options.use_crossing, options.search_memory_limit);
      ks_of.g = std::numeric_limits<double>::quiet_NaN();  // h changed
    }
    const Vertex u = search_.top();
    const Values ux = search_.top_values();
    std::int32_t ux_, uy_, uz_;
    layer.decode(u, ux_, uy_, uz_);
    const Key k_new = calculate_key_at(layer, u, ux, ux_, uy_, uz_);
    Hood h;
    if (search_.before(top, k_new)) {
      search_.set_queued(u, ux, k_new);
      ++stats_.queue_updates;
    } else if (ux.g > ux.rhs) {
      const double gu = ux.rhs;
      search_.set_consistent(u, gu);
      ++stats_.queue_updates;
      ++stats_.expansions;
      ++run_expansions_;
      ++run_work_;
      // Only neighbours whose rhs drops change; start and k_m are fixed within this loop, so
      // the others' queue entries stay valid.
      lower_neighbours<D>(layer, u, gu, ux_, uy_, uz_);
    } else {
      const double g_old = ux.g;
      search_.set_values(u, Values{kInf, ux.rhs});  // still queued; key fixed below
      ++stats_.expansions;
      ++run_expansions_;
      ++run_work_;
      layer.gather_at<D>(ux_, uy_, uz_, h);
      for (const Move& m : moves) {
        const double c = layer.edge(h, m);
        if (c == kInf)
          continue;
        const Vertex s = CostLayer::neighbour(u, m);
        if (s == goal_v_)
          continue;
        Values sx = search_.values(s);
        // s rested on u: its rhs is c + g_old, or up to 2^-40 above it when u was lowered by
        // less than that without lowering s (see the overconsistent case).
        const double via_u = c + g_old;
        if (sx.rhs >= via_u && sx.rhs - via_u <= kLowerTolerance * sx.rhs) {
          const double recomputed =
              raised_rhs_at<D>(layer, s, sx.rhs, ux_ + m.dx, uy_ + m.dy, uz_ + m.dz);
          ++run_work_;
          if (recomputed != sx.rhs) {
            sx.rhs = recomputed;
            update_vertex_at(layer, s, sx, ux_ + m.dx, uy_ + m.dy, uz_ + m.dz);
          }
        }
      }
      double rhs_u = ux.rhs;
      if (u != goal_v_ && rhs_u == g_old)
        rhs_u = min_successor_of(layer, u, h);
      update_vertex_at(layer, u, Values{kInf, rhs_u}, ux_, uy_, uz_);
    }
  }
  return RunEnd::finished;
}

void DStarLite::drop_bounds_for_change(const CostLayer& layer, const std::vector<Vertex>& changed) {
  if (!fresh_ && h_.region_bound().active()) {
    const double worst = h_.region_bound().max_value();
    std::vector<Vertex> sorted = changed;
    std::sort(sorted.begin(), sorted.end());
    double drop = 0.0;
    search_.for_each_queued([&](Vertex v) {
      if (std::binary_search(sorted.begin(), sorted.end(), v)) {
        drop = std::max(drop, worst);
        return;
      }
      std::int32_t x, y, z;
      layer.decode(v, x, y, z);
      const double fwd = forward_.active() ? forward_.at(layer, v, x, y, z).h : 0.0;
      const double old = std::max(h_.heuristic_at(layer, x, y, z), fwd);
      drop = std::max(drop, old - std::max(h_.heuristic_at(layer, x, y, z, false), fwd));
    });
    km_ += drop;
  }
  (void)h_.drop_region();
}

std::vector<Vertex> DStarLite::affected_vertices(const CostLayer& layer,
                                                 const std::vector<Vertex>& changed,
                                                 const std::vector<Vertex>& seeds) {
  // The changed vertices, sorted and unique (a recomputation appends them box by box, each box
  // in order); then each move's copy of them, shifted by its offset, is sorted too, and a merge
  // of the sorted lists (a heap of one head per list) gives the union in order without sorting
  // 27 times as many vertices.
  std::vector<Vertex> base = changed;
  if (!std::is_sorted(base.begin(), base.end()))
    std::sort(base.begin(), base.end());
  base.erase(std::unique(base.begin(), base.end()), base.end());
  std::vector<Vertex> extra = seeds;
  std::sort(extra.begin(), extra.end());
  std::vector<std::ptrdiff_t> offsets{0};
  for (const Move& m : layer.moves())
    offsets.push_back(m.offset);
  // A head: the next vertex of list i (i < offsets.size(): base shifted by offsets[i]; else the
  // seeds) at position p.
  struct Head {
    Vertex v;
    std::size_t list;
    std::size_t p;
  };
  const auto later = [](const Head& a, const Head& b) { return a.v > b.v; };
  std::vector<Head> heads;
  if (!base.empty()) {
    for (std::size_t i = 0; i < offsets.size(); ++i)
      heads.push_back(Head{CostLayer::neighbour(base[0], offsets[i]), i, 0});
  }
  if (!extra.empty())
    heads.push_back(Head{extra[0], offsets.size(), 0});
  std::make_heap(heads.begin(), heads.end(), later);
  std::vector<Vertex> out;
  out.reserve(base.size() * 4 + extra.size());
  while (!heads.empty()) {
    std::pop_heap(heads.begin(), heads.end(), later);
    Head& h = heads.back();
    if (out.empty() || out.back() != h.v)
      out.push_back(h.v);
    const bool seed = h.list == offsets.size();
    const std::vector<Vertex>& list = seed ? extra : base;
    if (++h.p < list.size()) {
      h.v = seed ? list[h.p] : CostLayer::neighbour(list[h.p], offsets[h.list]);
      std::push_heap(heads.begin(), heads.end(), later);
    } else {
      heads.pop_back();
    }
  }
  return out;
}

void DStarLite::repair(const CostLayer& layer, const std::vector<Vertex>& changed,
                       const std::vector<Vertex>& seeds) {
  if (fresh_ || (changed.empty() && seeds.empty()))
    return;
  if (has_start_)
    h_.note_changes_near_start(layer, changed);
  sync_start(layer);
  if (fresh_)
    return;  // h could drop without bound: the next plan searches afresh
  if (h_.crossing_weakened())
    drop_crossing(layer);
  const std::vector<Vertex> affected = affected_vertices(layer, changed, seeds);
  for (const Vertex v : affected) {
    if (!layer.interior(v))
      continue;
    Values x = search_.values(v);
    // Untouched (g = rhs = infinity) with no successor of finite g: its rhs stays infinite and
    // it stays consistent. Most cells a growing map adds are such, far from the search's reach.
    if (x.g == kInf && x.rhs == kInf && v != goal_v_ && !search_.queued(v) &&
        std::none_of(layer.moves().begin(), layer.moves().end(),
                     [&](const Move& m) { return search_.g(CostLayer::neighbour(v, m)) != kInf; }))
      continue;
    x.rhs = v == goal_v_ ? 0.0 : min_successor(layer, v);  // the goal's rhs is 0 by definition
    update_vertex(layer, v, x);  // also re-keys a queued vertex for the current k_m
  }
}

bool DStarLite::extract_path(const CostLayer& layer, const GridGeometry& geo,
                             PlanResult& out) const {
  out.cells.clear();
  out.cost = out.length_cells = 0.0;
  Vertex v = h_.start_v();
  out.cells.push_back(layer.cell_of(v));
  while (v != goal_v_) {
    double best = kInf, best_cost = kInf, best_step = 0.0;
    Vertex next = v;
    Hood h;
    layer.gather(v, h);
    for (const Move& m : layer.moves()) {
      const double c = layer.edge(h, m);
      if (c == kInf)
        continue;
      const Vertex s = CostLayer::neighbour(v, m);
      const double value = c + search_.g(s);
      if (value < best) {
        best = value;
        best_cost = c;
        best_step = m.step;
        next = s;
      }
    }
    const double here = search_.g(v);
    if (best == kInf || !(search_.g(next) < here) ||
        std::abs(best - here) > 1e-9 * std::max(1.0, here)) {
      out.cells.clear();
      out.cost = out.length_cells = 0.0;
      return false;
    }
    out.cost += best_cost;
    out.length_cells += best_step;
    v = next;
    out.cells.push_back(layer.cell_of(v));
  }
  out.length_m = out.length_cells * geo.resolution_m;
  out.points.reserve(out.cells.size());
  for (const Cell& c : out.cells)
    out.points.push_back(geo.to_world(c));
  return true;
}

void DStarLite::relayout(const CostLayer& old_layer, const Relayout& to, const CellBox& kept) {
  const auto map = [&](Vertex v) {
    std::int32_t x, y, z;
    old_layer.decode(v, x, y, z);
    return to.index(x, y, z);
  };
  // Touched vertices that are kept keep their values and queue entries; the others were reset
  // by the caller (forget).
  const auto keep = [&](Vertex v) {
    std::int32_t x, y, z;
    old_layer.decode(v, x, y, z);
    return x >= kept.lo.x && x <= kept.hi.x && y >= kept.lo.y && y <= kept.hi.y && z >= kept.lo.z &&
           z <= kept.hi.z;
  };
  SearchState moved = search_.relabelled(to.size(), keep, map);
  h_.shift(to.t);
  search_ = std::move(moved);
}

}  // namespace dsp::detail
