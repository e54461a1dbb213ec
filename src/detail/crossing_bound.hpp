// A lower bound on how much "heavy" space (cells costing at least C_u: unknown cells, and free
// cells whose risk lifts them that high) any path between the start and a vertex must cross,
// for the planner's heuristic (see StartHeuristic::heuristic_at in detail/heuristic.hpp).
//
// The graph: the planner's legal moves (8 or 26 neighbours, no corner cutting). A
// move u -> v weighs x(u) + x(v) half units, x = 1 for a heavy cell and 0 otherwise. D(v) is the
// least weight of a path from the goal to v, found by a bucketed breadth-first search (weights
// 0, 1, 2) that stops at a level L: every vertex with D < L is stored, every other one has
// D >= L. Stored levels fit a byte (L <= 254).
//
// Why it bounds costs: a move u -> v costs |step| (C(u) + C(v)) / 2 >= C_f |step| +
// (C_u - C_f) (x(u) + x(v)) / 2, since C >= C_f + (C_u - C_f) x. So a path from s to v costs at
// least C_f octile(s, v) + (C_u - C_f) / 2 * D(s, v), and D(s, v) >= D(goal, s) - D(goal, v)
// (D is a distance of an undirected graph). With K = min(D(goal, s), L):
//     h_U(v) = C_f octile(s, v) + (C_u - C_f) / 2 * max(0, K - min(D(v), L))
// is admissible; it is consistent because min(D, L) changes by at most the move's weight along a
// move, and h_U(s) = 0. The search from the goal then sees, at every vertex on the goal's side
// of unknown space, the unknown cells still to cross, instead of flooding everything cheaper.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "detail/vertex.hpp"

namespace dsp::detail {

class CrossingBound {
 public:
  static constexpr std::uint8_t kNone = 255;  ///< not stored: D >= L
  static constexpr std::uint8_t kMaxLevel = 254;

  /// The search from `goal` over a box of `n` vertices. `neighbours(u, f)` calls f(v) for every
  /// legal move u -> v of the planner; `heavy(v)` is x(v). It stops when `start` is reached (then
  /// L = D(start)), at level kMaxLevel, or when everything reachable is stored. Returns false,
  /// leaving the bound inactive, when it would be useless (K == 0).
  template <class Neighbours, class Heavy>
  bool build(std::size_t n, Vertex goal, Vertex start, Neighbours&& neighbours, Heavy&& heavy) {
    deactivate();
    level_.assign(n, kNone);
    visits_ = 0;
    // buckets_[d % 3] holds the vertices queued with tentative level d: moves add 0, 1 or 2.
    for (auto& b : buckets_)
      b.clear();
    level_[goal] = 0;
    buckets_[0].push_back(goal);
    std::uint32_t d = 0;
    bool stopped_early = false;
    for (;; ++d) {
      std::vector<Vertex>& bucket = buckets_[d % 3];
      if (bucket.empty() && buckets_[(d + 1) % 3].empty() && buckets_[(d + 2) % 3].empty())
        break;  // everything reachable is stored
      if (d >= kMaxLevel) {
        stopped_early = true;
        break;
      }
      // Vertices of level d, the 0-weight moves appending to the same bucket.
      for (std::size_t i = 0; i < bucket.size(); ++i) {
        const Vertex u = bucket[i];
        if (level_[u] != d)
          continue;  // reached at a lower level since it was queued
        if (u == start) {
          stopped_early = true;  // level d is incomplete: L = d = D(start)
          break;
        }
        ++visits_;
        const std::uint32_t xu = heavy(u) ? 1 : 0;
        neighbours(u, [&](Vertex v) {
          const std::uint32_t w = xu + (heavy(v) ? 1 : 0);
          const std::uint32_t dv = d + w;
          if (dv < level_[v] && dv <= kMaxLevel) {
            level_[v] = static_cast<std::uint8_t>(dv);
            buckets_[dv % 3].push_back(v);
          }
        });
      }
      if (stopped_early)
        break;
      bucket.clear();
    }
    // Levels >= L were only tentative: drop them, so that a stored level is exact.
    limit_ = stopped_early ? d : kMaxLevel + 1;
    for (auto& b : buckets_) {
      for (const Vertex v : b) {
        if (level_[v] >= limit_)
          level_[v] = kNone;
      }
      b.clear();
      b.shrink_to_fit();
    }
    active_ = true;
    if (cap(start) == 0)
      deactivate();
    return active_;
  }
  [[nodiscard]] bool active() const { return active_; }
  /// min(D(v), L), in half units; for the start vertex it is K.
  [[nodiscard]] std::uint32_t cap(Vertex v) const {
    const std::uint32_t l = level_[v];
    return l < limit_ ? l : limit_;
  }
  /// max(0, K - min(D(v), L)) in half units, for the K given.
  [[nodiscard]] std::uint32_t deficit(std::uint32_t k, Vertex v) const {
    const std::uint32_t c = cap(v);
    return k > c ? k - c : 0;
  }
  /// Vertices the last build() expanded.
  [[nodiscard]] std::size_t visits() const { return visits_; }
  void deactivate() {
    active_ = false;
    level_.clear();
    level_.shrink_to_fit();
  }
  [[nodiscard]] std::size_t memory_bytes() const { return level_.capacity(); }

 private:
  bool active_ = false;
  std::vector<std::uint8_t> level_;
  std::vector<Vertex> buckets_[3];
  std::uint32_t limit_ = 0;  // L
  std::size_t visits_ = 0;
};

}  // namespace dsp::detail
