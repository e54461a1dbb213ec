// The forward bound: exact costs from the start, taken from a finished forward search, as a lower
// bound for D* Lite's heuristic (see StartHeuristic for the heuristic it is combined with).
//
// Why: D* Lite searches from the goal, and its keys carry h, a lower bound on the cost from the
// start. When every route pays dear cells near the start (a start in a risk region, a narrow
// passage of risk cells a few cells on, an unknown cell to cross), an octile h does not see them
// and the backward search expands every cell that is cheaper to reach from the goal than they
// are: millions of vertices where a forward A* expands thousands (shared/repro/plan-tail). A
// forward search pays those costs first. So plan() races the backward search against a forward
// one (a D* Lite run with start and goal swapped, which on this undirected graph is an A* from
// the start towards the goal); when the forward search finishes first its result becomes this
// bound, and the backward search, with h = max(h, bound), then expands little more than the
// path: every vertex off the optimal paths has a key above the start's.
//
// The bound. Let d(v) be the cost from the start a to v and C* = d(goal), both as the forward
// search found them, h_f its heuristic (a lower bound on the cost from v to the goal, consistent),
// and X the vertices it expanded (closed): d is exact on X, and when it stopped every vertex it
// had not expanded had key d'(v) + h_f(v) >= C* for its tentative d', so
//     raw(v) = d(v) for v in X,   raw(v) = C* - h_f(v) otherwise
// is a lower bound on d(v) for every v: a shortest path from a to v leaves X at some w whose
// tentative cost was exact, and C* <= d(w) + h_f(w) <= d(w) + d(w, v) + h_f(v) = d(v) + h_f(v).
// It is consistent (raw(u) <= c(u, v) + raw(v) for every move): on X and off X it is a distance
// and a distance minus a consistent function; across the border (u in X, v not) d(v) <= d(u) + c
// and d(v) + h_f(v) >= C* give C* - h_f(v) <= d(u) + c, and d(u) + h_f(u) <= C* with
// h_f(v) <= c + h_f(u) give d(u) <= c + C* - h_f(v). raw(a) = 0.
//
// Start moves: when the start moves from a to b with b in X, the bound is
//     h_B(v) = max(0, raw(v) - d(b))
// admissible since raw(v) <= d(a, v) <= d(a, b) + d(b, v), consistent (a shift and a maximum with
// 0), and 0 at b; it drops by at most d(b) - d(old b) anywhere, which k_m absorbs. A start outside
// X drops the bound.
//
// Map changes: a cost that rises keeps raw a lower bound (distances only grow) and consistent
// (|raw(u) - raw(v)| <= the old c <= the new c); a cost that drops, or a move that becomes legal,
// may break both, so the planner drops the bound then (h falls by at most C* - d(b), which k_m
// absorbs). So does a relayout of the box (the bound's vertex numbering).
//
// Rounding: d is summed in floating point by the forward search, lowered only by more than 2^-40
// of its value (DStarLite::kLowerTolerance), so raw can exceed the true bound by about that
// fraction; the keys are coarse (coarse_k1) by far more, and the path found is checked
// (DStarLite::extract_path) as before.
//
// Memory: the forward search's state (8 bytes per vertex it touched, in pages, plus its page
// table) with its queue released.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>

#include "detail/cost_layer.hpp"
#include "detail/heuristic.hpp"
#include "detail/search_state.hpp"

namespace dsp::detail {

class ForwardBound {
 public:
  static constexpr double kInf = CostLayer::kInf;

  /// The bound at v, and whether it is exact there (v was expanded by the forward search).
  struct Value {
    double h;
    bool exact;
  };

  [[nodiscard]] bool active() const { return active_; }

  /// The result of a finished forward search: its state (from the planner's start), its
  /// heuristic (towards the planner's goal) and C*, the cost it found. `state` is swapped with
  /// the bound's previous state, so that the forward search reuses its page table instead of
  /// allocating one for every race.
  void install(SearchState& state, const StartHeuristic& towards_goal, double c_star) {
    std::swap(state_, state);
    state_.release_queue();
    towards_goal_ = towards_goal;
    c_star_ = c_star;
    offset_ = 0.0;
    active_ = true;
  }

  /// h_B(v) at vertex v of padded coordinates (x, y, z). Precondition: active().
  [[nodiscard]] Value at(const CostLayer& layer, Vertex v, std::int32_t x, std::int32_t y,
                         std::int32_t z) const {
    const double d = state_.closed_g(v);
    if (d != kInf)
      return Value{std::max(0.0, d - offset_), true};
    return Value{std::max(0.0, c_star_ - towards_goal_.heuristic_at(layer, x, y, z) - offset_),
                 false};
  }

  /// The start is now vertex v: returns by how much the bound can have dropped anywhere (what k_m
  /// must absorb). A start the forward search did not expand drops the bound.
  [[nodiscard]] double move_start(Vertex v) {
    if (!active_)
      return 0.0;
    const double d = state_.closed_g(v);
    if (d == kInf)
      return drop();
    const double fell = std::max(0.0, d - offset_);
    offset_ = d;
    return fell;
  }

  /// Switches the bound off; returns by how much it can have dropped anywhere: it was at most
  /// C* - d(b) (raw <= C*: an expanded vertex had d <= its key <= C*).
  [[nodiscard]] double drop() {
    const double fell = active_ ? std::max(0.0, c_star_ - offset_) : 0.0;
    release();
    return fell;
  }
  /// Switches the bound off and frees its pages and queue, keeping its page table: install()
  /// hands it to the next forward search, which then does not make (and, on a small map, commit)
  /// a table of its own for every plan (on geb079.bt a 473 kB table, about 120 page faults and
  /// a fill per plan, several times a short plan's search).
  void release() {
    active_ = false;
    state_.release_pages();
    towards_goal_.release();
  }
  /// release(), and the page table goes too (the box changed).
  void reset() {
    release();
    state_ = SearchState{};
  }

  [[nodiscard]] double c_star() const { return c_star_; }
  /// The region graph of the forward search's heuristic (the planner's own, after a copy).
  void set_graph(RegionGraph* graph) { towards_goal_.set_graph(graph); }
  [[nodiscard]] std::size_t memory_bytes() const { return state_.memory_bytes(); }

 private:
  bool active_ = false;
  SearchState state_;            // the forward search's g (exact on the vertices it expanded)
  StartHeuristic towards_goal_;  // its heuristic: from the planner's goal
  double c_star_ = kInf;
  double offset_ = 0.0;  // d(b) of the current start b
};

}  // namespace dsp::detail
