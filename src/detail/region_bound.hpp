// The region bound: a lower bound on the cost from a source vertex (the search's start) to every
// vertex, from an abstraction of the cost layer that knows its topology: which cells connect to
// which, around which walls, through how much unknown space.
//
// The abstraction (RegionGraph, one per cost layer; region_bound.cpp builds it):
//  - A cell is light (passable, cost below C_u), heavy (cost C_u or more: unknown space) or
//    blocked. A piece is a connected part (26-adjacency in 3D, 8 in 2D) of the light or of the
//    heavy cells of one block of the cost layer (8^3 or 16^2 cells).
//  - A region is a set of pieces of one class, connected, whose breadth-first levels (a search
//    over the pieces of the class) fall in one band of kBandBlocks levels: the levels run across
//    a tunnel, so a region is a length of tunnel and its doors are cross-sections.
//  - The rock B is one region: the tiles (32 x 32 x 32 cells, 32 x 32 in 2D) that hold no light
//    cell and the uniformly unknown blocks of the others, most of a mine's box, stored as
//    nothing. Its cells are taken as passable with cost C_u.
//  - A door joins two regions R, R' where cells of one touch cells of the other; it has two
//    sides, (R, R') holding R's cells of the door and its partner (R', R), each with a bounding
//    box. A door is a patch at most kPatch cells wide along each axis when a light region is on
//    either side, so that a box does not reach along a tunnel or across a slanted plug of unknown
//    cells. Every move between two regions joins the two sides of some door.
//
// The distances (RegionBound, one per search, for its source s): a Dijkstra over two nodes per
// side g, arrive(g) (R's cells of g, reached by a move from the partner) and depart(g) (R's cells
// of g, to leave by it), and a hub for B, with the edges
//  - s -> depart(g) for each side g of s's region R0: cmin(R0) octile(s, box(g)), where cmin(R)
//    is the least cost of R's cells;
//  - arrive(g) -> depart(g') for two sides of one region R (g' = g too: a U-turn):
//    cmin(R) octile(box(g), box(g')), the least octile distance between the boxes;
//  - depart(g) -> arrive(partner(g)) (or the hub, for a side towards B): (cmin(R) + cmin(R')) / 2,
//    the least cost of a move between the regions (a move costs |step| (C(u) + C(w)) / 2 >= that);
//  - hub -> arrive(g) for each side g towards B: the same crossing cost;
// and the bound at a vertex v of region R is
//     h(v) = min( cmin(R0) octile(s, v) if R = R0,  min over sides g of R of A(g) + cmin(R)
//     octile(v, box(g)) )
// with A(g) the distance of arrive(g); h(v) = D(hub) in B; +infinity where nothing is reached.
// (Arrive and depart nodes apart: a path of the door graph goes straight from the side where it
// entered a region to the side where it leaves, so it cannot chain through the box of a third
// side for free.)
//
// Proof that h is admissible (h(v) <= d(s, v)): first, A(g) <= d(s, x) for every cell x of g that
// a path reaches by a move from the partner. Take a shortest path to x and cut it where it moves
// between regions. Inside a region R it runs from where it entered (a cell of a side g'' reached
// from its partner, or s) to where it leaves (a cell of a side g'), and each of its moves costs
// at least cmin(R) |step|, so that part costs at least cmin(R) octile(box(g''), box(g'))
// (or cmin(R0) octile(s, box(g')) from s); each move between regions costs at least the crossing
// edge. So the path's cost is at least the length of a path of the door graph to arrive(g). (In
// B a path costs at least 0 between its doors: the hub.) Then for v in R, the last time a path to
// v enters R it does so at such a cell y of a side g (or it starts in R, at s), and the rest,
// inside R, costs at least cmin(R) octile(y, v) >= cmin(R) octile(box(g), v).
//
// Proof that h is consistent (h(u) <= c(u, w) + h(w) for every move u -> w):
//  - u, w in one region R: each term of the min is cmin(R) times an octile distance to a fixed
//    point or box, which changes by at most |step| along the move, and c(u, w) >= cmin(R) |step|;
//    a min of such terms keeps that. (In B, h is constant.)
//  - u in R, w in R' != R: u lies in a side g = (R, R') and w in its partner g'. First,
//    D(depart(g)) <= h(u): each term of h(u) is A(g'') + cmin(R) octile(u, box(g'')) for a side
//    g'' of R (g'' = g included), and the edge arrive(g'') -> depart(g) costs
//    cmin(R) octile(box(g''), box(g)) <= cmin(R) octile(u, box(g'')) since u is in box(g); the
//    start's term likewise. Then h(w) <= A(g') + 0 (w is in box(g')) <=
//    D(depart(g)) + (cmin(R) + cmin(R')) / 2 <= h(u) + c(u, w). The same holds with u and w
//    swapped, and with B's hub in place of g' (h = D(hub) in B).
// Supersets keep both proofs: more doors, larger boxes, a smaller cmin only loosen the bound.
// The maximum of this bound and the other admissible, consistent bounds of the heuristic is
// admissible and consistent too (heuristic.hpp).
//
// When the source moves from s to s', h_s(v) <= h_s(s') + h_s'(v) for every v: both are distances
// in one graph (the door graph with both sources; s' adds no shortcut, since arrive(g) -> s' ->
// depart(g') is never shorter than arrive(g) -> depart(g'): octile(box, box') <=
// octile(box, s') + octile(s', box')). So h drops by at most h_s(s'), which k_m absorbs (sync).
// When the costs change the graph goes stale and is made again when a search next wants it; h
// may then drop anywhere by at most the largest finite value it had (max_value()).
//
// Memory: 4 bytes per tile of the box; per tile holding a light cell, 8 bytes per block (its
// light and heavy cells' regions); per block whose cells of one class lie in several regions, 4
// bytes per cell; regions (40 bytes) and door sides (48 bytes); the bound: 8 bytes a side.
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
    Box box;                  ///< of its cells (padded coordinates); empty for the rock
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

  /// Makes the graph of `layer`.
  void build(const CostLayer& layer);
  /// Whether the graph was built for the layer's current costs.
  [[nodiscard]] bool built() const { return built_; }
  /// The layer's costs changed: the graph is made again when a search next wants it,
  /// so that map updates and plans that end early pay nothing for it.
  void mark_stale() {
    built_ = false;
    ++version_;
  }
  /// Counts up with every build and change: a bound solved for an older version must be solved
  /// again.
  [[nodiscard]] std::uint64_t version() const { return version_; }
  /// Time taken by the last build, seconds.
  [[nodiscard]] double build_seconds() const { return build_s_; }
  /// How many times the graph was built.
  [[nodiscard]] std::uint64_t builds() const { return builds_; }
  /// What build(layer) would cost, in expansions of a search on the layer: a fixed price per
  /// block of codes with storage of its own (the blocks of the tiles holding light cells are
  /// nearly all such blocks) and per block of the box, from the builds of the 0.2 m mines,
  /// freiburg1_360.bt, geb079.bt, Complex.3dmap and maze512-1-0.map against the expansions of
  /// their searches (2026-12-22, on a loaded machine): 6-30 us a block in 3D, 2-20 us in 2D,
  /// where an expansion takes about 0.5 and 0.15 us. An estimate (the trigger of the heuristic
  /// that compares it with a search's work, heuristic.hpp), not a bound.
  [[nodiscard]] static std::uint64_t build_work(const CostLayer& layer);
  /// What RegionBound::solve costs on this graph, in expansions: a part per edge of its
  /// Dijkstra (the arrive -> depart edges of a region of n sides are n^2) and per side (measured
  /// as build_work: 2-5 ns an edge and about 0.2 us a side). Made by build().
  [[nodiscard]] std::uint64_t solve_work() const { return solve_work_; }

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
    const std::int32_t n = kTile >> block_bits_;
    const std::int32_t lx = (x & (kTile - 1)) >> block_bits_, ly = (y & (kTile - 1)) >> block_bits_;
    const std::int32_t lz = tile_bits_z_ == 0 ? 0 : (z & (kTile - 1)) >> block_bits_z_;
    const std::size_t bi = static_cast<std::size_t>(lx + n * (ly + n * lz));
    const std::uint32_t e = block_region_[info.blocks + 2 * bi + (cls - 1)];
    if ((e & kMixedBit) == 0)
      return e;
    // A block whose cells of this class lie in several regions: a label per cell.
    const std::int32_t bx = x & ((1 << block_bits_) - 1), by = y & ((1 << block_bits_) - 1);
    const std::int32_t bz = tile_bits_z_ == 0 ? 0 : z & ((1 << block_bits_z_) - 1);
    return labels_[(e & ~kMixedBit) +
                   static_cast<std::size_t>(bx + ((by + (bz << block_bits_)) << block_bits_))];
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
    std::uint32_t blocks = kNone;  // the tile's first entry in block_region_
  };
  [[nodiscard]] std::size_t tile_index(std::int32_t tx, std::int32_t ty, std::int32_t tz) const {
    return static_cast<std::size_t>(tx) +
           static_cast<std::size_t>(ntx_) *
               (static_cast<std::size_t>(ty) + static_cast<std::size_t>(nty_) * tz);
  }

  bool built_ = false;
  std::uint64_t version_ = 0;
  double build_s_ = 0.0;
  std::uint64_t builds_ = 0;
  std::uint64_t solve_work_ = 0;
  int tile_bits_z_ = kTileBits;  // 0 in 2D (a tile is one cell high)
  int block_bits_ = 3, block_bits_z_ = 3;
  std::int32_t ntx_ = 0, nty_ = 0, ntz_ = 0;
  std::vector<std::uint8_t> code_class_;  // by code: kBlocked, kLight or kHeavy
  std::vector<std::uint32_t> tile_;       // by tile of the box: index in tiles_, or kNone (rock)
  std::vector<TileInfo> tiles_;
  /// Per cost-layer block of each light tile, its light and its heavy cells' region (kNone when
  /// it has none), or kMixedBit and the offset in labels_ of a region per cell of the block.
  std::vector<std::uint32_t> block_region_;
  std::vector<std::uint32_t> labels_;
  static constexpr std::uint32_t kMixedBit = 0x80000000u;
  std::vector<Region> regions_;  // [0] is the rock
  std::vector<Side> sides_;      // by region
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
    settled_ = 0;
  }
  /// h(v) at padded coordinates (x, y, z) for a cell of code `code`, capped at max_value():
  /// where the door graph reaches nothing the bound says "at least max_value()", not +infinity,
  /// so that every change of it is a finite drop that k_m can absorb (a queued key of +infinity
  /// could never be brought back to a lower bound). min(h, constant) stays admissible and
  /// consistent. Precondition: current().
  [[nodiscard]] double at(const CostLayer& layer, std::int32_t x, std::int32_t y, std::int32_t z,
                          std::uint16_t code) const;
  /// h(v) without the cap: +infinity proves that no path joins v and the source.
  [[nodiscard]] double uncapped(const CostLayer& layer, std::int32_t x, std::int32_t y,
                                std::int32_t z, std::uint16_t code) const;
  [[nodiscard]] bool source_is(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return x == sx_ && y == sy_ && z == sz_;
  }
  /// The largest finite value h takes anywhere (bounds its drop when the graph changes).
  [[nodiscard]] double max_value() const { return max_value_; }
  [[nodiscard]] std::size_t memory_bytes() const {
    return dist_.capacity() * sizeof(double) + order_.capacity() * sizeof(std::uint32_t);
  }
  /// D of side k (+infinity when not reached), of the rock's hub for k = sides().size().
  [[nodiscard]] double distance(std::size_t k) const { return k < dist_.size() ? dist_[k] : hub_; }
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
