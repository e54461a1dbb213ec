// The race policy of Planner::plan: which searches answer a plan, and in what turns.
//
// Three searches can answer a plan (detail/forward_bound.hpp says why):
//  - the repair of the kept search (a replan), D* Lite from the goal;
//  - a fresh backward search from the goal (the first plan's own search, or the spare);
//  - a forward search from the start (D* Lite with start and goal swapped: an A* towards the
//    goal). It cannot answer alone, since later repairs need the backward search's state, but
//    when it finishes first its exact costs become the backward search's forward bound, with
//    which the backward search expands little more than the path.
// A first plan runs its backward search alone for first_alone expansions (most plans end there:
// the forward search would only double them), then the forward search joins. A repair runs alone
// until it has done alone_factor times the work W of the last fresh search of this planner (most
// repairs end there and pay nothing), then the fresh backward search and the forward search join.
// Racers take turns of `turn` expansions, the one that has done the least work so far
// (DStarLite::work(); the forward search's divided by forward_weight, or the backward searches'
// when the goal lies in unknown space: choose_shares) going next, so a plan costs at most its
// alone part plus a few times the work of the cheapest: when the favoured search wins,
// (1 + racers / weight) times its own work. The safety net (a repair past twice the vertex slots
// it holds, which D* Lite never needs) abandons the repair. The turn, the first plan's alone part
// and the repair's alone factor are RaceOptions (planner.hpp), their defaults measured
// (BENCHMARKS.md). The factor: 1x and 2x doubled the median replan near the robot on geb079 and
// Warframe Simple (repairs of about a fresh search's work that the race then doubled); 4x kept
// those medians.
//
// Invariant: whichever search wins, the kept search afterwards is a finished D* Lite search for
// the current costs, start and goal (a loser's state is released, its counts added to the
// winner's), so that the next plan can repair it; a search that could not finish (stopped, out
// of memory, or no path proved by the forward search) leaves the kept search either resumable or
// invalidated, never half swapped.
#pragma once

#include <cstdint>

#include "detail/cost_layer.hpp"
#include "detail/dstar_lite.hpp"
#include "dsp/geometry.hpp"
#include "dsp/planner.hpp"

namespace dsp::detail {

/// The searches a planner races (its members), and what the policy keeps between its plans.
struct RaceSearches {
  DStarLite& dstar;  // the kept search, its heuristic and k_m
  /// The fresh search raced against a repair; between plans it holds only its page table.
  DStarLite& spare;
  /// The forward search raced against the backward ones (from the goal: D* Lite with start and
  /// goal swapped); released after each plan, or moved into the winner's forward bound.
  DStarLite& forward;
  std::uint64_t& last_fresh_work;  // DStarLite::work() of the last fresh search that finished
};

/// One plan's search on `searches` with the current layer, start and goal: the first plan's race
/// or the repair's, the path check and its retries (see the file comment). Writes the path into
/// `out` on Status::ok; returns ok, no_path or interrupted, and throws std::bad_alloc when a
/// search could not grow (the caller then invalidates the kept search).
Status run_plan_search(const RaceSearches& searches, const CostLayer& layer,
                       const SearchOptions& options, const StopCondition& stop,
                       const GridGeometry& geometry, PlanResult& out);

}  // namespace dsp::detail
