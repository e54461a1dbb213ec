#include "detail/race.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <limits>
#include <new>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

namespace dsp::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using RunEnd = DStarLite::RunEnd;

Status as_status(RunEnd e) {
  return e == RunEnd::finished ? Status::ok : Status::interrupted;
}

/// One plan's race: the searches, the options and the stop condition it runs with.
class Race {
 public:
  Race(const RaceSearches& searches, const CostLayer& layer, const SearchOptions& options,
       const StopCondition& stop)
      : dstar_(searches.dstar),
        spare_(searches.spare),
        forward_(searches.forward),
        last_fresh_work_(searches.last_fresh_work),
        layer_(layer),
        options_(options),
        forward_options_(options),
        stop_(stop),
        race_(options.race),
        backward_share_(options.race.forward_weight) {
    // The forward search has no crossing bound (that bound is the backward search's, for its
    // goal).
    forward_options_.use_crossing = false;
  }

  // One pass normally. If the path check fails (rounding left a tie between the start's key and
  // a stale vertex on the greedy walk), expand the ties; as a last resort search afresh (a fresh
  // search has no stale values).
  Status search(const GridGeometry& geometry, PlanResult& out) {
    if (!dstar_.fresh())
      dstar_.sync_start(layer_);  // may make it fresh (h dropped without bound)
    const bool repairing = !dstar_.fresh();
    if (dstar_.fresh())
      dstar_.initialise(layer_);
    else
      dstar_.begin_plan();
    for (int attempt = 0; attempt < 3; ++attempt) {
      if (attempt > 0)
        ++dstar_.stats().repairs;
      if (attempt == 2)
        dstar_.initialise(layer_);
      Status st = Status::ok;
      if (attempt == 0 && repairing) {
        st = race();
      } else if (attempt == 0) {
        st = first_plan();
        if (st == Status::ok || st == Status::no_path)
          last_fresh_work_ = dstar_.work() + forward_work_;
      } else {
        st = as_status(
            dstar_.compute_shortest_path(layer_, options_, stop_, /*expand_ties=*/attempt == 1));
        if (attempt == 2)
          last_fresh_work_ = dstar_.work();
      }
      if (st != Status::ok)
        return st;
      if (dstar_.search().g(dstar_.start_v()) == kInf)
        return Status::no_path;
      if (dstar_.extract_path(layer_, geometry, out))
        return Status::ok;
    }
    return Status::no_path;
  }

 private:
  // Whoever loses is released; its counts join the winner's.
  struct Release {
    Race& r;
    ~Release() {
      for (DStarLite* d : {&r.spare_, &r.forward_}) {
        SearchStats& w = r.dstar_.stats();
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
  void begin_fresh(DStarLite& d, bool forward, std::size_t limit) {
    if (d.search().capacity() != dstar_.search().capacity())
      d.reset(layer_.box_size());
    d.stats() = SearchStats{};
    d.search().set_memory_limit(limit);
    const Vertex from = forward ? dstar_.goal_v() : dstar_.start_v();
    std::int32_t x, y, z;
    layer_.decode(from, x, y, z);
    d.set_start(from, x, y, z);
    d.set_goal(forward ? dstar_.start_v() : dstar_.goal_v());
    d.set_lazy_escape(!forward);  // the bound needs the forward search's final h from the start
    d.set_island(forward);        // a fresh search each plan, from the goal (heuristic.hpp)
    d.initialise(layer_);
  }

  // The forward search finished first: no path (it expanded everything the start reaches), or
  // C* and the bound that `backward` gets and then finishes with.
  Status adopt_forward(DStarLite& backward) {
    ++backward.stats().forward_wins;
    if (forward_.search().g(forward_.start_v()) == kInf)
      return Status::no_path;
    backward.install_forward(std::move(forward_));
    return as_status(backward.compute_shortest_path(layer_, options_, stop_));
  }

  // The memory bound shared between the kept search and `racers` others: each gets an equal
  // part of what the kept search leaves (returned; the kept search's own bound is lowered to its
  // use plus that part).
  std::size_t extra_limit(std::size_t racers) {
    if (options_.search_memory_limit == 0)
      return 0;
    const std::size_t used = dstar_.search().memory_bytes();
    const std::size_t part =
        used < options_.search_memory_limit
            ? std::max<std::size_t>(1, (options_.search_memory_limit - used) / (racers + 1))
            : 1;
    dstar_.search().set_memory_limit(used + part);
    return part;
  }

  // The racers' shares once the forward search has begun: a backward search's work counts
  // times `backward_share_`, the forward search's times `forward_share_`, and the one with the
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
  void choose_shares() {
    const double unknown = layer_.params().unknown_cost;
    // Leaving the goal's region (the forward search's start region) costs at least an unknown
    // cell more than a free path would, and leaving the start's does not.
    const auto behind = [&](const DStarLite& d) {
      return layer_.cost_at(d.start_v()) >= unknown || d.heuristic().escape().extra >= unknown;
    };
    // A long crossing (the island bound's ball around the goal, which the backward search
    // floods, holds more cells than every light cell of the map, which the forward one floods
    // at most) is the forward search's.
    const Island& island = forward_.heuristic().island();
    const bool long_crossing = island.active && island.ball > island.light;
    const bool goal_behind = behind(forward_) && !behind(dstar_) && !long_crossing;
    backward_share_ = goal_behind ? 1 : race_.forward_weight;
    forward_share_ = goal_behind ? race_.forward_weight : 1;
    // A backward search with the region bound (the forward search has none: its result must
    // outlive the bound's graph) takes equal turns: on the 0.2 m mines it alone expanded
    // 0.5-1.8 M vertices where the forward search, given three times its share, won with
    // 2.2-7.1 M in all (docs/design/search.md).
    if (dstar_.heuristic().region_bound().active()) {
      backward_share_ = 1;
      forward_share_ = 1;
    }
  }

  // The parallel race (RaceOptions::parallel). Each racer runs to its end on a thread of its own,
  // the first on the caller's, and all stop as soon as one finishes (each checks every 256
  // iterations). The caller's thread alone calls the stop condition: while its racer runs, from
  // its loop; after, while it waits. When the caller's racer ends without finishing (its safety
  // net), `next` may give it another to run (the duo's fresh backward search). Returns the racer
  // that finished first, or nullptr when none did (the stop condition held, or every racer ended
  // otherwise: each Racer says how). An allocation failure ends only its own racer.
  struct Racer {
    DStarLite* search = nullptr;
    const SearchOptions* options = nullptr;
    bool safety_net = false;
    RunEnd end = RunEnd::budget;
    bool out_of_memory = false;
  };
  Racer* run_parallel(std::vector<Racer*> racers, const std::function<Racer*()>& next = {}) {
    std::atomic<Racer*> winner{nullptr};
    std::atomic<bool> halt{false};
    interrupted_ = false;
    std::atomic<int> running{static_cast<int>(racers.size()) - 1};
    const auto over = [&] {
      return winner.load(std::memory_order_relaxed) != nullptr ||
             halt.load(std::memory_order_relaxed);
    };
    const auto body = [&](Racer* r, const StopCondition& stop) {
      try {
        r->end = r->search->compute_shortest_path(layer_, *r->options, stop, false, r->safety_net);
        if (r->end == RunEnd::finished) {
          Racer* none = nullptr;
          winner.compare_exchange_strong(none, r);
        }
      } catch (const std::bad_alloc&) {
        r->out_of_memory = true;
      }
    };
    std::vector<std::thread> threads;
    threads.reserve(racers.size());
    try {
      for (std::size_t i = 1; i < racers.size(); ++i) {
        threads.emplace_back([&, r = racers[i]] {
          body(r, over);
          running.fetch_sub(1);
        });
      }
    } catch (const std::system_error&) {
      // No thread for the rest: they do not race (the others do).
      running.store(static_cast<int>(threads.size()));
    }
    const StopCondition caller_stop = [&] {
      if (over())
        return true;
      if (stop_ && stop_()) {
        interrupted_ = true;
        halt.store(true);
        return true;
      }
      return false;
    };
    for (Racer* r = racers[0]; r != nullptr;) {
      body(r, caller_stop);
      r = (r->end == RunEnd::safety_net && !over() && next) ? next() : nullptr;
    }
    while (running.load() > 0 && !over()) {
      if (stop_ && stop_()) {
        interrupted_ = true;
        halt.store(true);
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    }
    halt.store(true);  // the caller's racer ended: the others stop too, if none won
    for (std::thread& th : threads)
      th.join();
    return winner.load();
  }

  // Whether the racers run at the same time (RaceOptions::parallel; not with the region bound,
  // whose graph a backward search makes when it first wants it).
  [[nodiscard]] bool parallel() const { return race_.parallel && !options_.use_region; }

  // A first plan: the backward search, raced by the forward search after first_alone
  // expansions.
  Status first_plan() {
    if (!race_.forward_search)
      return as_status(dstar_.compute_shortest_path(layer_, options_, stop_));
    const std::uint64_t turn = race_.turn_expansions;
    RunEnd e = RunEnd::budget;
    if (race_.first_alone_expansions > 0) {
      e = dstar_.compute_shortest_path(layer_, options_, stop_, false, false,
                                       race_.first_alone_expansions);
      if (e != RunEnd::budget)
        return as_status(e);
    }
    Release release{*this};
    bool forward_alive = true;
    try {
      begin_fresh(forward_, true, extra_limit(1));
      choose_shares();
    } catch (const std::bad_alloc&) {
      forward_alive = false;
    }
    if (forward_alive && parallel()) {
      Racer back{&dstar_, &options_}, fwd{&forward_, &forward_options_};
      Racer* const w = run_parallel({&back, &fwd});
      forward_work_ = forward_.work();
      if (w == &back)
        return Status::ok;
      if (w == &fwd) {
        const Status st = adopt_forward(dstar_);
        if (st == Status::no_path)
          dstar_.invalidate();
        return st;
      }
      if (back.out_of_memory)
        throw std::bad_alloc();
      return Status::interrupted;  // the backward search ends only by finishing, a stop or memory
    }
    while (true) {
      if (!forward_alive || dstar_.work() * backward_share_ <= forward_.work() * forward_share_) {
        e = dstar_.compute_shortest_path(layer_, options_, stop_, false, false,
                                         forward_alive ? turn : 0);
        if (e != RunEnd::budget)
          return as_status(e);
        continue;
      }
      try {
        const RunEnd f =
            forward_.compute_shortest_path(layer_, forward_options_, stop_, false, false, turn);
        forward_work_ = forward_.work();
        if (f == RunEnd::stopped)
          return Status::interrupted;
        if (f == RunEnd::finished) {
          const Status st = adopt_forward(dstar_);
          if (st == Status::no_path)
            dstar_.invalidate();  // its own search did not finish: the next plan starts afresh
          return st;
        }
      } catch (const std::bad_alloc&) {
        forward_alive = false;  // no room for it: the backward search goes on alone
        forward_.release();
      }
    }
  }

  // The repair to its end, with the safety net (no other search beside it).
  Status repair_alone() {
    return as_status(dstar_.compute_shortest_path(layer_, options_, stop_, false, true));
  }

  // A replan: the repair, raced by a fresh backward search and the forward search.
  Status race() {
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
    const std::uint64_t turn = race_.turn_expansions;
    // A repair after a cost drop runs alone for at least this many expansions: 65,536 with the
    // default first_alone_expansions, about 50 ms.
    const std::uint64_t duo_alone_floor = 32 * race_.first_alone_expansions;
    using LostForward = DStarLite::LostForward;
    const LostForward lost = dstar_.take_lost_forward();
    const bool duo = lost == LostForward::cost_drop && race_.forward_search;
    const std::uint64_t alone = lost == LostForward::relayout ? 0
                                : duo
                                    ? std::max<std::uint64_t>(duo_alone_floor, last_fresh_work_ / 4)
                                    : race_.repair_alone_factor * last_fresh_work_;
    RunEnd e = RunEnd::budget;
    do {
      e = dstar_.compute_shortest_path(layer_, options_, stop_, false, true, turn);
    } while (e == RunEnd::budget && dstar_.work() < alone);
    if (e == RunEnd::finished || e == RunEnd::stopped)
      return as_status(e);
    bool repair_alive = e == RunEnd::budget;
    if (!repair_alive)
      ++dstar_.stats().safety_restarts;
    if (repair_alive && options_.search_memory_limit != 0 &&
        dstar_.search().memory_bytes() + (std::size_t{1} << 20) > options_.search_memory_limit)
      return repair_alone();
    Release release{*this};
    bool spare_alive = true, forward_alive = race_.forward_search;
    const std::size_t limit = extra_limit(forward_alive ? 2 : 1);
    // The fresh backward search: at once, or in a duo only if the repair runs away.
    const auto start_spare = [&] {
      try {
        begin_fresh(spare_, false, limit);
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
        begin_fresh(forward_, true, limit);
        choose_shares();
      }
    } catch (const std::bad_alloc&) {
      forward_alive = false;
    }
    // The fresh backward search won (possibly with the forward bound): it replaces the repair.
    const auto fresh_won = [&] {
      std::swap(dstar_, spare_);
      last_fresh_work_ = dstar_.work() + forward_.work();
      if (repair_alive)
        ++dstar_.stats().fresh_wins;
      return Status::ok;
    };
    // The forward search finished: the bound goes to the fresh backward search if it runs, else
    // to the repair (it holds for the current costs and start).
    const auto forward_won = [&]() -> Status {
      if (forward_.search().g(forward_.start_v()) == kInf) {
        ++dstar_.stats().forward_wins;
        dstar_.invalidate();  // no path, proved by the forward search
        return Status::no_path;
      }
      if (!spare_alive) {
        const Status st = adopt_forward(dstar_);
        if (st == Status::ok)
          last_fresh_work_ = dstar_.work();
        return st;
      }
      const std::uint64_t racer_work = forward_.work();
      const Status st = adopt_forward(spare_);
      if (st != Status::ok)
        return st;
      std::swap(dstar_, spare_);
      last_fresh_work_ = dstar_.work() + racer_work;
      if (repair_alive)
        ++dstar_.stats().fresh_wins;
      return Status::ok;
    };
    if (parallel() && (spare_alive || forward_alive)) {
      Racer rep{&dstar_, &options_, true}, spr{&spare_, &options_},
          fwd{&forward_, &forward_options_};
      std::vector<Racer*> racers;
      if (repair_alive)
        racers.push_back(&rep);
      if (spare_alive)
        racers.push_back(&spr);
      if (forward_alive)
        racers.push_back(&fwd);
      // In a duo the fresh backward search starts on the caller's thread if the repair runs away.
      const std::function<Racer*()> next = [&]() -> Racer* {
        if (spare_alive)
          return nullptr;
        start_spare();
        return spare_alive ? &spr : nullptr;
      };
      Racer* const w = run_parallel(racers, next);
      if (rep.out_of_memory)
        throw std::bad_alloc();
      if (rep.end == RunEnd::safety_net) {
        ++dstar_.stats().safety_restarts;
        repair_alive = false;
      }
      spare_alive = spare_alive && !spr.out_of_memory;
      if (w == &rep)
        return Status::ok;
      if (w == &spr)
        return fresh_won();
      if (w == &fwd)
        return forward_won();
      if (interrupted_) {
        if (!repair_alive)
          dstar_.invalidate();  // the repair ran away: start afresh next time
        return Status::interrupted;
      }
      if (!repair_alive)
        throw std::bad_alloc();  // the repair ran away and no fresh search found room
      return repair_alone();
    }
    while (true) {
      if (!spare_alive && !forward_alive) {
        if (!repair_alive)
          throw std::bad_alloc();  // the repair ran away and no fresh search found room
        return repair_alone();
      }
      // The racer with the least work so far, counted with its share, goes next.
      enum { kRepair, kSpare, kForward } next = kRepair;
      std::uint64_t least = repair_alive ? dstar_.work() * backward_share_ : ~std::uint64_t{0};
      if (spare_alive && spare_.work() * backward_share_ < least) {
        next = kSpare;
        least = spare_.work() * backward_share_;
      }
      if (forward_alive && forward_.work() * forward_share_ < least)
        next = kForward;
      if (next == kRepair) {
        const RunEnd r = dstar_.compute_shortest_path(layer_, options_, stop_, false, true, turn);
        if (r == RunEnd::finished)
          return Status::ok;
        if (r == RunEnd::stopped)
          return Status::interrupted;
        if (r == RunEnd::safety_net) {
          ++dstar_.stats().safety_restarts;
          repair_alive = false;
          if (duo)
            start_spare();
        }
        continue;
      }
      try {
        if (next == kSpare) {
          const RunEnd f =
              spare_.compute_shortest_path(layer_, options_, stop_, false, false, turn);
          if (f == RunEnd::finished)
            return fresh_won();
          if (f == RunEnd::stopped) {
            if (!repair_alive)
              dstar_.invalidate();  // the repair ran away: start afresh next time
            return Status::interrupted;
          }
          continue;
        }
        const RunEnd f =
            forward_.compute_shortest_path(layer_, forward_options_, stop_, false, false, turn);
        if (f == RunEnd::stopped) {
          if (!repair_alive)
            dstar_.invalidate();
          return Status::interrupted;
        }
        if (f == RunEnd::finished)
          return forward_won();
      } catch (const std::bad_alloc&) {
        // No room for this fresh search: the others go on.
        if (next == kSpare) {
          spare_alive = false;
          spare_.release();
        } else {
          forward_alive = false;
          forward_.release();
        }
      }
    }
  }

  DStarLite& dstar_;
  DStarLite& spare_;
  DStarLite& forward_;
  std::uint64_t& last_fresh_work_;
  const CostLayer& layer_;
  const SearchOptions& options_;
  SearchOptions forward_options_;
  const StopCondition& stop_;
  const RaceOptions& race_;
  std::uint64_t backward_share_, forward_share_ = 1;
  std::uint64_t forward_work_ = 0;  // the forward search's work in a first plan
  bool interrupted_ = false;        // run_parallel: the stop condition held
};

}  // namespace

Status run_plan_search(const RaceSearches& searches, const CostLayer& layer,
                       const SearchOptions& options, const StopCondition& stop,
                       const GridGeometry& geometry, PlanResult& out) {
  Race race(searches, layer, options, stop);
  return race.search(geometry, out);
}

}  // namespace dsp::detail
