// The region bound: a lower bound on the cost from a source vertex (the search's start) to every
// vertex, from an abstraction of the cost layer that knows its topology: which cells connect to
// which, around which walls, through how much unknown space.
//
// The abstraction (RegionGraph, one per cost layer):
//  - The box is cut into tiles of 32 x 32 x 32 cells (32 x 32 in 2D), aligned with its corner.
//  - A region is a connected part (26- or 8-adjacency) of the passable cells of one class inside
//    one tile: light cells (cost below C_u) or heavy ones (cost C_u or more, unknown space). Its
//    least cell cost is cmin(R). Tiles that hold no light cell are not cut: all of their cells
//    form one region, the rock B (cmin C_u), which is most of a mine's box and costs nothing to
//    store.
//  - A door side (R, R') is the set of cells of R adjacent to a cell of R' (another region), with
//    its bounding box; its partner is (R', R). Every move between two regions joins the two sides
//    of their door. (Adjacency is taken as 26-/8-adjacency, a superset of the legal moves, and B
//    is taken as passable everywhere: more doors only loosen the bound.)
//
// The distances (RegionBound, one per search, for its source s): a Dijkstra over the door sides
// finds D(g) for each side g, with the edges
//  - s -> g for each side g of s's region R0: cmin(R0) octile(s, box(g));
//  - g -> g' for two sides of one region R: cmin(R) octile(box(g), box(g')), the least octile
//    distance between the boxes (0 when they touch);
//  - g -> partner(g): (cmin(R) + cmin(R')) / 2, the least cost of a move between the regions
//    (a move costs |step| (C(u) + C(w)) / 2 and |step| >= 1);
//  - B's sides all meet in one node, the hub, at no cost (the rock's inside is not resolved).
// and the bound at a vertex v of region R is
//     h(v) = min( cmin(R0) octile(s, v) if R = R0,  min over sides g of R of D(g) + cmin(R)
//     octile(v, box(g)) )
// (h(v) = D(hub) in B; +infinity where no side of R is reached).
//
// Proof that h is admissible (h(v) <= d(s, v)): first, D(g) <= d(s, x) for every cell x of g.
// A path from s to x passes through a sequence of regions; inside a region R it runs from a cell
// of a side g (where it entered; or from s) to a cell of a side g' (where it leaves by a move to
// the next region), and each of its moves costs at least cmin(R) |step|, so that part costs at
// least cmin(R) octile(box(g), box(g')); each move between regions costs at least the partner
// edge. So the path's cost is at least the length of a path of the door graph, hence at least
// D(g). (Inside B the path's cost is at least 0, the hub's edges.) Then for v in R: the last time
// a path to v enters R it does so at a cell y of some side g of R (or it starts in R, at s), and
// the rest, inside R, costs at least cmin(R) octile(y, v) >= cmin(R) octile(box(g), v).
//
// Proof that h is consistent (h(u) <= c(u, w) + h(w) for every move u -> w):
//  - u, w in one region R: every term of the min is cmin(R) times an octile distance to a fixed
//    point or box, which changes by at most |step| along the move, and c(u, w) >= cmin(R) |step|;
//    a min of such terms keeps that. (In B, h is constant.)
//  - u in R, w in R' != R: u lies in the side g = (R, R') and w in its partner g'. First,
//    D(g) <= h(u): each term of h(u) is D(g'') + cmin(R) octile(u, box(g'')) for a side g'' of R
//    (or the start's term), and the door graph has the edge g'' -> g of cost
//    cmin(R) octile(box(g''), box(g)) <= cmin(R) octile(u, box(g'')) since u is in box(g); so
//    D(g) <= that term by the Dijkstra's triangle inequality. Then h(w) <= D(g') + 0 (w is in
//    box(g')) <= D(g) + (cmin(R) + cmin(R')) / 2 <= h(u) + c(u, w). The same holds with u and w
//    swapped, and with B's hub in place of g' (h = D(hub) in B).
// The maximum of this bound and the other admissible, consistent bounds of the heuristic is
// admissible and consistent too (heuristic.hpp).
//
// When the source moves from s to s', h_s(v) <= h_s(s') + h_s'(v) for every v: both are distances
// in one graph (the door graph with both sources; s' adds no shortcut between other nodes, since
// octile(box, box') <= octile(box, s') + octile(s', box')). So h drops by at most h_s(s'), which
// k_m absorbs (sync). When the costs change, the graph is made anew for the changed tiles and h
// may drop anywhere by at most the largest finite value it had (max_value()).
//
// Memory: per tile of the box 4 bytes; per tile that holds a light cell, its regions and door
// sides (about 40 bytes a side) and 4 bytes per cost-layer block of it (its regions by class);
// per block whose cells of one class belong to several regions, a byte per cell.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "detail/cost_layer.hpp"
#include "detail/vertex.hpp"

namespace dsp::detail {

/// The regions and door sides of a cost layer (see the top of this file).
class RegionGraph {
 public:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  static constexpr int kTileBits = 5;
  static constexpr std::int32_t kTile = 1 << kTileBits;
  static constexpr std::uint32_t kNone = 0xFFFFFFFFu;
  static constexpr std::uint32_t kRock = 0;  ///< region 0 is the rock B
  /// Cell classes.
  static constexpr std::uint8_t kBlocked = 0, kLight = 1, kHeavy = 2;

  struct Box {
    std::int32_t lo[3] = {std::numeric_limits<std::int32_t>::max(),
                          std::numeric_limits<std::int32_t>::max(),
                          std::numeric_limits<std::int32_t>::max()};
    std::int32_t hi[3] = {std::numeric_limits<std::int32_t>::min(),
                          std::numeric_limits<std::int32_t>::min(),
                          std::numeric_limits<std::int32_t>::min()};
    void add(std::int32_t x0, std::int32_t x1, std::int32_t y, std::int32_t z) {
      lo[0] = std::min(lo[0], x0);
      hi[0] = std::max(hi[0], x1);
      lo[1] = std::min(lo[1], y);
      hi[1] = std::max(hi[1], y);
      lo[2] = std::min(lo[2], z);
      hi[2] = std::max(hi[2], z);
    }
    [[nodiscard]] bool empty() const { return lo[0] > hi[0]; }
  };
  struct Region {
    double cmin = kInf;       ///< least cost of its cells
    std::uint32_t first = 0;  ///< its sides: sides_[first, first + count)
    std::uint32_t count = 0;
    std::uint8_t cls = kHeavy;
  };
  struct Side {
    Box box;                        ///< padded coordinates
    std::uint32_t region = 0;       ///< R
    std::uint32_t other = 0;        ///< R'
    std::uint32_t partner = kNone;  ///< the side (R', R); kNone when R' is the rock
    double cross = 0.0;             ///< (cmin(R) + cmin(R')) / 2
  };

  /// Makes the graph of `layer` (every tile).
  void build(const CostLayer& layer);
  /// Whether the graph was built.
  [[nodiscard]] bool built() const { return built_; }
  void clear() { *this = RegionGraph{}; }
  /// Counts up with every build: a bound solved for an older graph must be solved again.
  [[nodiscard]] std::uint64_t version() const { return version_; }

  /// The region of the passable cell at padded coordinates (x, y, z) whose code is `code`
  /// (kNone for a blocked cell).
  [[nodiscard]] std::uint32_t region_at(std::int32_t x, std::int32_t y, std::int32_t z,
                                        std::uint16_t code) const {
    const std::uint8_t cls = code_class_[code];
    if (cls == kBlocked)
      return kNone;
    const std::size_t t = tile_index(x >> kTileBits, y >> kTileBits, z >> tile_bits_z_);
    const std::uint32_t ti = tile_[t];
    if (ti == kNone)
      return kRock;
    const TileInfo& info = tiles_[ti];
    const std::uint32_t single = info.single[cls - 1];
    if (single != kNone)
      return single;
    return mixed_region(info, x, y, z, cls);
  }
  [[nodiscard]] const Region& region(std::uint32_t r) const { return regions_[r]; }
  [[nodiscard]] const std::vector<Region>& regions() const { return regions_; }
  [[nodiscard]] const std::vector<Side>& sides() const { return sides_; }
  /// The sides whose partner is the rock's hub.
  [[nodiscard]] const std::vector<std::uint32_t>& rock_sides() const { return rock_sides_; }
  [[nodiscard]] std::size_t memory_bytes() const;
  /// Tiles that hold a light cell (counted by build).
  [[nodiscard]] std::size_t light_tiles() const { return tiles_.size(); }

 private:
  struct TileInfo {
    std::int32_t tx = 0, ty = 0, tz = 0;
    /// The region of each class (light, heavy) when the tile has at most one of it, else kNone.
    std::uint32_t single[2] = {kNone, kNone};
    /// Else per cost-layer block of the tile and class, its region, or kMixed + the index of a
    /// per-cell label array in labels_.
    std::uint32_t blocks = kNone;  // index of the tile's first entry in block_region_
  };
  static constexpr std::uint32_t kMixedBit = 0x80000000u;
  [[nodiscard]] std::size_t tile_index(std::int32_t tx, std::int32_t ty, std::int32_t tz) const {
    return static_cast<std::size_t>(tx) +
           static_cast<std::size_t>(ntx_) *
               (static_cast<std::size_t>(ty) + static_cast<std::size_t>(nty_) * tz);
  }
  [[nodiscard]] std::uint32_t mixed_region(const TileInfo& info, std::int32_t x, std::int32_t y,
                                           std::int32_t z, std::uint8_t cls) const;

  bool built_ = false;
  std::uint64_t version_ = 0;
  int tile_bits_z_ = kTileBits;  // 0 in 2D (a tile is one cell high)
  int block_bits_ = 3, block_bits_z_ = 3;
  std::int32_t ntx_ = 0, nty_ = 0, ntz_ = 0;
  std::vector<std::uint8_t> code_class_;  // by code: kBlocked, kLight or kHeavy
  std::vector<std::uint32_t> tile_;       // by tile of the box: index in tiles_, or kNone (rock)
  std::vector<TileInfo> tiles_;
  std::vector<std::uint32_t> block_region_;  // per block of a tile with several regions, 2 each
  std::vector<std::uint32_t> labels_;        // per cell of a mixed block: its region
  std::vector<Region> regions_;              // [0] is the rock
  std::vector<Side> sides_;                  // by region
  std::vector<std::uint32_t> rock_sides_;

  friend class RegionGraphBuilder;
};

/// The region bound of one search: the door sides' distances D from its source (see the top of
/// this file).
class RegionBound {
 public:
  static constexpr double kInf = RegionGraph::kInf;

  /// Solves for source vertex (x, y, z) on `graph` (built for `layer`).
  void solve(const RegionGraph& graph, const CostLayer& layer, std::int32_t x, std::int32_t y,
             std::int32_t z);
  /// Whether a solution is held for `graph` as it is now (the graph it was solved on, or a copy
  /// of it: a copied planner rebinds its searches to its own graph).
  [[nodiscard]] bool current(const RegionGraph& graph) const {
    return active_ && version_ == graph.version();
  }
  /// The graph the solution belongs to now (a copy of the one it was solved on).
  void rebind(const RegionGraph* graph) { graph_ = graph; }
  [[nodiscard]] bool active() const { return active_; }
  void clear() {
    active_ = false;
    graph_ = nullptr;
  }
  /// h(v) at padded coordinates (x, y, z) for a cell of code `code`. Precondition: current().
  [[nodiscard]] double at(const CostLayer& layer, std::int32_t x, std::int32_t y, std::int32_t z,
                          std::uint16_t code) const;
  [[nodiscard]] bool source_is(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return x == sx_ && y == sy_ && z == sz_;
  }
  /// The largest finite value h takes anywhere (bounds its drop when the graph changes).
  [[nodiscard]] double max_value() const { return max_value_; }
  [[nodiscard]] std::size_t memory_bytes() const {
    return dist_.capacity() * sizeof(double) + order_.capacity() * sizeof(std::uint32_t);
  }
  /// Door sides settled by the last solve.
  [[nodiscard]] std::size_t settled() const { return settled_; }

 private:
  const RegionGraph* graph_ = nullptr;
  std::uint64_t version_ = 0;
  bool active_ = false;
  std::int32_t sx_ = 0, sy_ = 0, sz_ = 0;  // the source
  std::uint32_t source_region_ = RegionGraph::kNone;
  std::vector<double> dist_;          // by side
  std::vector<std::uint32_t> order_;  // by region, its sides in order of D
  double hub_ = kInf;                 // D of the rock
  double max_value_ = 0.0;
  std::size_t settled_ = 0;
};

}  // namespace dsp::detail
