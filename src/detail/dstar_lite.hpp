// D* Lite (Koenig & Likhachev 2002, the optimized version of Fig. 4) over a CostLayer, with a
// StartHeuristic.
//
// Owns: the search state (g, rhs and the queue U, for the touched vertices only:
// detail/search_state.hpp), the heuristic (whose start it is), the goal vertex, k_m, the counts
// of SearchStats, and the steps of the search: calculate_key, update_vertex,
// compute_shortest_path (with its safety-net flag and the crossing bound's trigger), the repair
// of the vertices around changed costs, and extract_path.
//
// Invariant (D* Lite's): for every vertex but the goal, rhs(v) = min over successors s of
// c(v, s) + g(s) (or above it by at most 2^-40 of rhs(v): a lowering by less than rounding is
// not applied, see compute_shortest_path), and rhs(goal) = 0; a vertex is queued exactly when it is
// inconsistent (g != rhs), with a key that is a lower bound on its key for the current heuristic
// and k_m (k_m covers every drop of h since the key was computed). The cost layer is not owned: a
// change of its costs must be followed by repair() with the vertices whose cost changed.
//
// The graph is undirected (c(u, v) == c(v, u), bit for bit), so Pred(u) == Succ(u).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "detail/cost_layer.hpp"
#include "detail/forward_bound.hpp"
#include "detail/heuristic.hpp"
#include "detail/search_state.hpp"
#include "dsp/planner.hpp"
#include "dsp/status.hpp"

namespace dsp::detail {

/// The planner's settings that a search reads (kept by Planner across its resets).
struct SearchOptions {
  /// A search that has expanded this many vertices in one call builds the crossing bound: below
  /// it the bound's own search would cost more than it can save.
  static constexpr std::uint64_t kCrossingTrigger = 4096;
  bool use_crossing = false;  // Planner::set_crossing_bound
  bool use_region = false;    // Planner::set_region_bound
  std::uint64_t crossing_trigger = kCrossingTrigger;
  std::size_t search_memory_limit = 0;  // for plan() only; 0: none
  RaceOptions race;                     // for plan() only
};

class DStarLite {
 public:
  static constexpr double kInf = CostLayer::kInf;
  /// A neighbour's rhs is lowered only by more than this fraction of it (rounding of equal-cost
  /// paths; see compute_shortest_path), and a raise recomputes every rhs that lies within it.
  static constexpr double kLowerTolerance = 0x1p-40;

  DStarLite() { h_.set_lazy_escape(true); }
  /// Whether the start region is built lazily (StartHeuristic::set_lazy_escape; the default).
  /// A forward search whose result becomes a forward bound must not be lazy: the bound's
  /// consistency needs d(u) + h(u) <= C* for every vertex it expanded with the final h, which a
  /// region built after u's expansion can break (forward_bound.hpp).
  void set_lazy_escape(bool lazy) { h_.set_lazy_escape(lazy); }
  /// Whether the heuristic has the island bound (StartHeuristic::set_island; default off).
  void set_island(bool on) { h_.set_island(on); }

  /// A search over a box of n vertices, with no start or goal yet: fresh.
  void reset(std::size_t n) {
    search_.reset(n);
    forward_.reset();
    has_start_ = false;
    km_ = 0.0;
    fresh_ = true;
  }
  /// Releases the search state's pages and queue (its page table, committed where it was
  /// written, is kept) and the heuristic's tables; the next search must
  /// start afresh.
  void release() {
    search_.release_pages();
    search_.set_memory_limit(0);
    h_.release();
    forward_.release();
    fresh_ = true;
  }
  /// The start: vertex v at padded coordinates (x, y, z). A moved start is absorbed by k_m at
  /// the next sync_start().
  void set_start(Vertex v, std::int32_t x, std::int32_t y, std::int32_t z) {
    h_.set_start(v, x, y, z);
    has_start_ = true;
  }
  void clear_start() { has_start_ = false; }
  void set_goal(Vertex v) { goal_v_ = v; }
  [[nodiscard]] Vertex start_v() const { return h_.start_v(); }
  [[nodiscard]] Vertex goal_v() const { return goal_v_; }

  /// Whether the next search must start afresh (initialise()).
  [[nodiscard]] bool fresh() const { return fresh_; }
  void invalidate() { fresh_ = true; }
  /// A fresh search: every g and rhs forgotten, k_m = 0, the start region made anew.
  void initialise(const CostLayer& layer);
  /// k_m absorbs the changes of the heuristic since keys were last computed (the start moved, or
  /// costs near it changed), keeping every queued key a lower bound.
  /// h = max(h_start, forward bound) drops by at most the larger of their drops.
  /// A drop without bound (the region bound had not reached the new start) makes the search
  /// fresh instead.
  void sync_start(const CostLayer& layer) {
    const double drop = std::max(h_.sync_start(layer), forward_.move_start(h_.start_v()));
    if (drop == kInf)
      fresh_ = true;
    else
      km_ += drop;
  }
  /// The region graph went stale (the costs or the layout changed): the region bound goes, and
  /// k_m absorbs the drop.
  void drop_region() {
    const double drop = h_.drop_region();
    if (!fresh_)
      km_ += drop;
  }
  /// The costs changed (the vertices `changed`, already recomputed in `layer`) and the region
  /// graph is about to go stale: the region bound goes, and k_m absorbs the largest drop of h
  /// over the queued vertices only (the keys k_m must keep lower bounds; a key
  /// computed later uses the new h). Near the start, where a finished search's queue lies, both
  /// bounds are small, so the repair keeps most of its queue in order, where a drop by the
  /// bounds' largest values would send all of it back through the queue. A queued vertex whose
  /// cost changed may read the old graph wrongly (its class may have changed): it counts the
  /// bounds' largest values. Call before RegionGraph::mark_stale.
  void drop_bounds_for_change(const CostLayer& layer, const std::vector<Vertex>& changed);
  /// The region graph the heuristic uses (StartHeuristic::set_graph), for this search and its
  /// forward bound.
  void set_regions(RegionGraph* graph) {
    h_.set_graph(graph);
    forward_.set_graph(graph);
  }
  /// Raises h with the result of a finished forward search from this search's start to its goal
  /// (forward_bound.hpp): `forward` searched with start and goal swapped. Queued keys stay lower
  /// bounds (h only rose); a stale key is fixed when it reaches the top.
  void install_forward(DStarLite&& forward) {
    const double c_star = forward.search_.g(forward.start_v());
    forward_.install(forward.search_, forward.h_, c_star);
    forward.release();  // the bound's previous state, if any: its pages go, its table stays
  }
  /// Switches the forward bound off (a cost dropped, or the box was relaid): k_m absorbs the
  /// drop of h.
  void drop_forward(bool relayout = false) {
    if (forward_.active())
      lost_forward_ =
          std::max(lost_forward_, relayout ? LostForward::relayout : LostForward::cost_drop);
    const double drop = forward_.drop();
    if (relayout)
      forward_.reset();  // its table is numbered for the old box
    if (!fresh_)
      km_ += drop;
  }
  /// Why the forward bound was dropped, if it was (ordered: a relayout outranks a cost drop).
  enum class LostForward : std::uint8_t { none, cost_drop, relayout };
  /// Whether a forward bound was dropped since the last call, and why (the repair then searches
  /// with the octile heuristic alone, which the bound had made up for); clears it.
  [[nodiscard]] LostForward take_lost_forward() {
    return std::exchange(lost_forward_, LostForward::none);
  }
  [[nodiscard]] const ForwardBound& forward() const { return forward_; }
  /// Switches the crossing bound off (a change made it invalid): h drops by at most
  /// crossing_weight() * K anywhere, which k_m absorbs.
  void drop_crossing(const CostLayer& layer) {
    const double drop = h_.drop_crossing(layer.params());
    if (!fresh_)
      km_ += drop;
  }
  /// The cost layer lost a block or a weight somewhere: the crossing bound may overestimate.
  void note_weakened() { h_.note_weakened(); }

  /// How a run of compute_shortest_path() ended.
  enum class RunEnd { finished, stopped, safety_net, budget };
  /// D* Lite's main loop. It runs until the start is consistent and no queued key is below the
  /// start's (the basic version's condition: the start's g is then final, not only its rhs). With
  /// `expand_ties` it also expands every vertex whose k1 equals the start's up to rounding.
  /// With `safety_net`, a search whose expansions since begin_plan() (or initialise()) pass
  /// twice the vertex slots it holds (plus 1024) ends with RunEnd::safety_net: every expanded
  /// vertex holds a slot, and D* Lite expands a vertex at most twice per call. With `budget` > 0
  /// it ends with RunEnd::budget after that many expansions; a later call resumes it.
  RunEnd compute_shortest_path(const CostLayer& layer, const SearchOptions& options,
                               const StopCondition& stop, bool expand_ties = false,
                               bool safety_net = false, std::uint64_t budget = 0);
  /// The expansions counted for the safety net and the crossing bound's trigger start again.
  void begin_plan() {
    run_expansions_ = 0;
    run_work_ = 0;
    fresh_run_ = false;
  }
  /// Work since begin_plan() or initialise(), in neighbourhood scans: an expansion scans its
  /// neighbourhood once, and a raise scans again the neighbourhood of every neighbour that
  /// rested on the raised vertex. A raise can thus cost many times a lowering expansion, so plan()
  /// balances a race by this count, not by expansions.
  [[nodiscard]] std::uint64_t work() const { return run_work_; }
  /// After cost changes: every move whose cost or legality changed has both ends within one cell
  /// of a changed cell, so those vertices (and the `seeds`) get their rhs recomputed and their
  /// queue entries updated. Nothing to do before the first search.
  void repair(const CostLayer& layer, const std::vector<Vertex>& changed,
              const std::vector<Vertex>& seeds);
  /// The vertices repair() updates: `changed`, their neighbours and `seeds`, sorted and unique.
  [[nodiscard]] static std::vector<Vertex> affected_vertices(const CostLayer& layer,
                                                             const std::vector<Vertex>& changed,
                                                             const std::vector<Vertex>& seeds);
  /// Follows the g values from the start to the goal: from each vertex, the move minimising
  /// c(s, s') + g(s'). After compute_shortest_path() this is a shortest path (D* Lite's theorem);
  /// the walk also checks it, so that rounding ties between a vertex on the path and a stale one
  /// can never yield a wrong path or a cycle: every step must keep c + g(s') == g(s) (up to
  /// rounding), so g strictly decreases. Returns false, with `out` emptied, when the check fails.
  [[nodiscard]] bool extract_path(const CostLayer& layer, const GridGeometry& geo,
                                  PlanResult& out) const;

  // ---- map growth ----
  /// A cell that leaves the map loses its values.
  void forget(Vertex v) { search_.forget(v); }
  /// The box is reallocated as `to`: the touched vertices of `kept` (padded coordinates of
  /// `old_layer`, the layout before the change) keep their values and queue entries, the others
  /// must have been forgotten; the start moves with them.
  void relayout(const CostLayer& old_layer, const Relayout& to, const CellBox& kept);

  /// Cells of the padded box [lo, hi] opened (a grown map's new cells, blocked padding before):
  /// the start region is stale when they are near it. Their moves to the old cells are repaired
  /// through repair()'s seeds.
  void note_opened(const CostLayer& layer, const Cell& lo, const Cell& hi) {
    if (has_start_)
      h_.note_box_near_start(layer, lo, hi);
  }
  [[nodiscard]] const SearchState& search() const { return search_; }
  [[nodiscard]] SearchState& search() { return search_; }
  [[nodiscard]] const StartHeuristic& heuristic() const { return h_; }
  [[nodiscard]] double km() const { return km_; }
  [[nodiscard]] SearchStats& stats() { return stats_; }
  [[nodiscard]] std::size_t memory_bytes() const {
    return search_.memory_bytes() + h_.memory_bytes() + forward_.memory_bytes();
  }

 private:
  /// The key of vertex v, at padded coordinates (x, y, z), with values n.
  [[nodiscard]] Key calculate_key_at(const CostLayer& layer, Vertex v, const Values& n,
                                     std::int32_t x, std::int32_t y, std::int32_t z) const {
    const double m = std::min(n.g, n.rhs);
    double h = h_.heuristic_at(layer, x, y, z);
    if (!forward_.active())
      return Key{coarse_k1(m + h + km_), tie_key(n)};
    const ForwardBound::Value b = forward_.at(layer, v, x, y, z);
    h = std::max(h, b.h);
    // Among equal k1, a vertex the forward search expanded comes before one it did not (its
    // bound is exact there, so a tie with the start's key means a vertex on an optimal path;
    // off the forward search's vertices a tie only says that the bound is not tight): the
    // search then walks the optimal path to the start instead of the plateau of vertices with a
    // straight line to the goal. Underconsistent vertices keep their place (tie_key).
    const double k2 = tie_key(n);
    return Key{coarse_k1(m + h + km_), b.exact || k2 < 0.0 ? k2 : k2 + 1.0};
  }
  /// compute_shortest_path() on a box of dimension D (pad_z() == D - 2).
  template <int D>
  RunEnd run(const CostLayer& layer, const SearchOptions& options, const StopCondition& stop,
             bool expand_ties, bool safety_net, std::uint64_t budget);
  /// The expansion of an overconsistent u, made consistent with g = gu, at padded coordinates
  /// (ux, uy, uz): every neighbour whose rhs drops through u is updated.
  template <int D>
  void lower_neighbours(const CostLayer& layer, Vertex u, double gu, std::int32_t ux,
                        std::int32_t uy, std::int32_t uz);
  // The hot steps of the loop are defined here, in the class (inline), as they were in the
  // planner's single class: the inner loop depends on their being inlined.
  [[nodiscard]] double min_successor(const CostLayer& layer, Vertex u) const {
    Hood h;
    layer.gather(u, h);
    return min_successor_of(layer, u, h);
  }
  /// The raise's recomputation of rhs(u) = `rhs` after a successor's g rose: rhs itself if some
  /// successor still gives at most rhs (no other successor's g fell without lowering rhs below
  /// it by more than kLowerTolerance, so the new least value lies within that tolerance of rhs,
  /// the slack a lowering leaves anyway), else the least c(u, s) + g(s). The scan stops at the
  /// first such successor: on plateaus of equal-cost paths most raised neighbours have one.
  template <int D>
  [[nodiscard]] double raised_rhs_at(const CostLayer& layer, Vertex u, double rhs, std::int32_t x,
                                     std::int32_t y, std::int32_t z) const {
    Hood h;
    layer.gather_at<D>(x, y, z, h);
    return min_successor_of(layer, u, h, rhs);
  }
  /// The least c(u, s) + g(s) over u's successors s, with u's neighbourhood h gathered; or
  /// `enough` as soon as a successor gives at most that.
  [[nodiscard]] double min_successor_of(const CostLayer& layer, Vertex u, const Hood& h,
                                        double enough = -kInf) const {
    double best = kInf;
    for (const Move& m : layer.moves()) {
      const double c = layer.edge(h, m);
      if (c == kInf)
        continue;
      const double via = c + search_.g(CostLayer::neighbour(u, m));
      if (via <= enough)
        return enough;
      best = std::min(best, via);
    }
    return best;
  }
  void update_vertex(const CostLayer& layer, Vertex u, const Values& x) {
    std::int32_t ux, uy, uz;
    layer.decode(u, ux, uy, uz);
    update_vertex_at(layer, u, x, ux, uy, uz);
  }
  /// UpdateVertex(u) with u's new values x (g and rhs) and padded coordinates: queued with its
  /// key when inconsistent, out of the queue (storing g = rhs) when consistent.
  void update_vertex_at(const CostLayer& layer, Vertex u, const Values& x, std::int32_t ux,
                        std::int32_t uy, std::int32_t uz) {
    if (x.g != x.rhs) {
      search_.set_queued(u, x, calculate_key_at(layer, u, x, ux, uy, uz));
      ++stats_.queue_updates;
    } else if (search_.queued(u)) {
      search_.set_consistent(u, x.g);
      ++stats_.queue_updates;
    }
  }

  SearchState search_;  // g, rhs and the queue U, for the touched vertices only
  StartHeuristic h_;
  ForwardBound forward_;  // exact costs from a forward search, when one finished first
  LostForward lost_forward_ = LostForward::none;  // see take_lost_forward
  Vertex goal_v_ = 0;
  bool has_start_ = false;
  double km_ = 0.0;
  std::uint64_t run_expansions_ = 0;  // since begin_plan() or initialise()
  std::uint64_t run_work_ = 0;        // see work()
  bool fresh_ = true;                 // the search must be initialised by the next plan()
  bool fresh_run_ = false;            // searching from scratch since initialise(), not a repair
  SearchStats stats_;
};

}  // namespace dsp::detail
