// The planner's cost layer: C(v) for every vertex of a padded box around the grid, as 16-bit
// codes, with the vertex indexing and the moves of the 8- or 26-neighbourhood.
//
// Owns: the padded box (sizes, the origin offset of the grid window in it, pad_z), the
// neighbourhood (Move, Hood, gather/edge/neighbour), the code tables of the cost parameters, the
// codes, their recomputation over regions of changed cells, and the code array's part of a
// relayout for map growth. It does not own the grid: the functions that read cell states take it.
//
// Invariant: code(v) is the code of C(v) for the current grid and parameters, for every vertex of
// the window; every other vertex of the box (the padding, at least one cell on each side along x
// and y, and z in 3D) has code 0, cost +infinity, which makes every move into or across it
// illegal, so that neighbours are found by adding a constant offset to a vertex index
// (detail/vertex.hpp), with no bounds checks on the vertex. (The padding is not stored: a read
// outside the window returns 0.)
//
// Memory: 16-bit cost codes (C(v) is a function of the cell's state and its squared distance to
// the nearest obstacle, a small set of values looked up in a table), in blocks of 8^3 (3D) or
// 16^2 (2D) cells allocated only where the codes are not uniform (code_blocks.hpp): the unknown
// space out of every obstacle's risk radius, most of a mine's box, costs 4 bytes per block.
//
// The graph is undirected (c(u, v) == c(v, u), bit for bit), so Pred(u) == Succ(u).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "detail/code_blocks.hpp"
#include "detail/obstacle_distance.hpp"
#include "detail/vertex.hpp"
#include "dsp/cost_model.hpp"
#include "dsp/grid.hpp"

namespace dsp::detail {

/// One of the 8 (2D) or 26 (3D) moves, in padded linear offsets.
struct Move {
  std::int32_t dx = 0, dy = 0, dz = 0;
  std::ptrdiff_t offset = 0;  ///< from u to v
  double step = 1.0;          ///< |step| in cell units
  int hood = 0;               ///< index of v in u's neighbourhood (see Hood)
  std::uint32_t mask = 0;     ///< neighbourhood bits of v and of the other cells of the box
};

/// The costs of the 3x3 (2D) or 3x3x3 (3D) cells around a vertex, loaded once per expansion:
/// every move's legality is then one mask test, since a move's box lies in this neighbourhood.
struct Hood {
  double c[27];
  std::uint32_t blocked;  ///< bit k set when cell k has cost +infinity
};

/// The 8- (D = 2) or 26-neighbourhood (D = 3) at compile time, by hood cell
/// k = (dx + 1) + 3 (dy + 1) + 9 (dz + 1) (dz = 0 in 2D): the moves of CostLayer::moves() in the
/// same order (k ascending, the centre skipped), with the same masks and steps (bit for bit: a
/// unit test compares them), for the search's inner loop, where a mask and a step known at
/// compile time cost no load.
template <int D>
struct Stencil {
  static_assert(D == 2 || D == 3);
  static constexpr int kCells = D == 2 ? 9 : 27;
  static constexpr int kCentre = kCells / 2;
  static constexpr std::int32_t dx(int k) { return k % 3 - 1; }
  static constexpr std::int32_t dy(int k) { return k / 3 % 3 - 1; }
  static constexpr std::int32_t dz(int k) { return D == 2 ? 0 : k / 9 - 1; }
  /// |step| of the move to cell k: sqrt(1), sqrt(2) or sqrt(3), correctly rounded (as std::sqrt).
  static constexpr std::array<double, kCells> kStep = [] {
    constexpr double kSteps[4] = {0.0, 1.0, 1.4142135623730951, 1.7320508075688772};
    std::array<double, kCells> a{};
    for (int k = 0; k < kCells; ++k)
      a[k] = kSteps[dx(k) * dx(k) + dy(k) * dy(k) + dz(k) * dz(k)];
    return a;
  }();
  /// The cells of the box spanned by the move to cell k, but the centre (Move::mask).
  static constexpr std::array<std::uint32_t, kCells> kMask = [] {
    std::array<std::uint32_t, kCells> a{};
    for (int k = 0; k < kCells; ++k) {
      std::uint32_t m = 0;
      for (const std::int32_t az : {0, dz(k)}) {
        for (const std::int32_t ay : {0, dy(k)}) {
          for (const std::int32_t ax : {0, dx(k)})
            m |= 1u << ((ax + 1) + 3 * (ay + 1) + (D == 2 ? 0 : 9 * (az + 1)));
        }
      }
      a[k] = m & ~(1u << kCentre);
    }
    return a;
  }();
};

/// The blocks of the code store (code_blocks.hpp) at compile time: 16 x 16 cells in 2D, 8 x 8 x 8
/// in 3D (kBlockBits2d, kBlockBits3d), as BlockArray chooses them.
template <int D>
struct BlockShape {
  static constexpr int kBitsX = D == 2 ? kBlockBits2d : kBlockBits3d;
  static constexpr int kBitsY = kBitsX;
  static constexpr int kBitsZ = D == 2 ? 0 : kBlockBits3d;
  static constexpr std::int32_t kX = 1 << kBitsX, kY = 1 << kBitsY, kZ = 1 << kBitsZ;
  static constexpr std::int32_t kMaskX = kX - 1, kMaskY = kY - 1, kMaskZ = kZ - 1;
  /// The offset in a block from a cell to its neighbour (dx, dy, dz) in the same block.
  static constexpr std::ptrdiff_t offset(std::int32_t dx, std::int32_t dy, std::int32_t dz) {
    return dx + (static_cast<std::ptrdiff_t>(dy) << kBitsX) +
           (static_cast<std::ptrdiff_t>(dz) << (kBitsX + kBitsY));
  }
};

/// A box of changed cells and how far around it costs may change.
struct Region {
  CellBox box;
  std::int32_t margin;
};

/// A new padded box for map growth: its sizes and how far the kept cells move in padded
/// coordinates (`t`).
struct Relayout {
  std::int32_t px = 0, py = 0, pz = 0;
  Cell t{};
  [[nodiscard]] std::size_t size() const {
    return static_cast<std::size_t>(px) * static_cast<std::size_t>(py) *
           static_cast<std::size_t>(pz);
  }
  /// The new vertex of the old padded coordinates (x, y, z).
  [[nodiscard]] Vertex index(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return static_cast<Vertex>(
        static_cast<std::size_t>(x + t.x) +
        static_cast<std::size_t>(px) *
            (static_cast<std::size_t>(y + t.y) + static_cast<std::size_t>(py) * (z + t.z)));
  }
};

/// Division by a fixed divisor d >= 2, as a multiplication by c = ceil(2^64 / d) keeping the
/// high 64 bits of the 128-bit product: exact for every numerator n < 2^N when d <= 2^(64 - N)
/// (Lemire, Kaser and Kurz 2019, "Faster remainder by direct computation", theorem 1 with
/// F = 64: c d - 2^64 < d <= 2^(64 - N)). The cost layer divides vertices (< box_size) by px and
/// quotients (< py pz) by py; GridGeometry::valid() bounds the padded box (below 2^40 cells,
/// sides at most 2^23) so that both hold.
class FastDivisor {
 public:
  FastDivisor() = default;
  explicit FastDivisor(std::uint64_t d) : m_(~std::uint64_t{0} / d + 1) {}
  [[nodiscard]] std::uint64_t operator()(std::uint64_t n) const {
    __extension__ using Wide = unsigned __int128;
    return static_cast<std::uint64_t>((static_cast<Wide>(m_) * n) >> 64);
  }

 private:
  std::uint64_t m_ = 0;
};

class CostLayer {
 public:
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  // ---- building ----
  /// The layer of `grid` and `params`: a box with one cell of padding on each side. Returns
  /// whether a cell lost its block or its weight (see recompute_costs).
  bool build(const OccupancyGrid& grid, const CostParams& params);
  [[nodiscard]] const CostParams& params() const { return params_; }
  /// An upper bound of the bytes build(grid, params) allocates for blocks of codes (the active
  /// blocks: those within the risk radius, in whole blocks, of a block of the grid holding a
  /// known cell), without building. Precondition: params.validate() == ok.
  [[nodiscard]] static std::size_t block_bytes_estimate(const OccupancyGrid& grid,
                                                        const CostParams& params);

  // ---- the box and its indexing ----
  [[nodiscard]] std::int32_t px() const { return px_; }
  [[nodiscard]] std::int32_t py() const { return py_; }
  [[nodiscard]] std::int32_t pz() const { return pz_; }
  [[nodiscard]] std::int32_t pad_z() const { return pad_z_; }  ///< 1 in 3D, 0 in 2D
  [[nodiscard]] std::size_t box_size() const {
    return static_cast<std::size_t>(px_) * static_cast<std::size_t>(py_) *
           static_cast<std::size_t>(pz_);
  }
  [[nodiscard]] Vertex vertex(const Cell& c) const {
    return static_cast<Vertex>((c.x + ox_) +
                               static_cast<std::int64_t>(px_) *
                                   ((c.y + oy_) + static_cast<std::int64_t>(py_) * (c.z + oz_)));
  }
  /// The padded coordinates of v. Divisions by px and py as multiplications (FastDivisor): the
  /// search decodes every vertex it expands, and two hardware divisions were a tenth of a 2D
  /// expansion's time.
  void decode(Vertex v, std::int32_t& x, std::int32_t& y, std::int32_t& z) const {
    const std::uint64_t t = div_px_(v);
    const std::uint64_t w = div_py_(t);
    x = static_cast<std::int32_t>(v - t * static_cast<std::uint64_t>(px_));
    y = static_cast<std::int32_t>(t - w * static_cast<std::uint64_t>(py_));
    z = static_cast<std::int32_t>(w);
  }
  [[nodiscard]] Cell cell_of(Vertex v) const {
    std::int32_t x, y, z;
    decode(v, x, y, z);
    return Cell{x - ox_, y - oy_, z - oz_};
  }
  /// Whether v is a cell of the window (not padding).
  [[nodiscard]] bool interior(Vertex v) const {
    std::int32_t x, y, z;
    decode(v, x, y, z);
    return x >= ox_ && y >= oy_ && z >= oz_ && x < ox_ + size_x_ && y < oy_ + size_y_ &&
           z < oz_ + size_z_;
  }

  // ---- moves ----
  [[nodiscard]] const std::vector<Move>& moves() const { return moves_; }
  void gather(Vertex u, Hood& h) const {
    if (pad_z_ == 0) {
      gather<2>(u, h);
    } else {
      gather<3>(u, h);
    }
  }
  /// gather() for a box of dimension D (pad_z() == D - 2).
  template <int D>
  void gather(Vertex u, Hood& h) const {
    std::int32_t x, y, z;
    decode(u, x, y, z);
    gather_at<D>(x, y, z, h);
  }
  /// gather() of the vertex at padded coordinates (x, y, z) (the search has them decoded).
  /// When the 3 x 3 (x 3) cells around it lie in the window and in one block (most cells: see
  /// block_array.hpp), the codes are read at fixed offsets from the vertex's own, inline; else
  /// gather_edge() reads them.
  template <int D>
  [[gnu::always_inline]] inline void gather_at(std::int32_t x, std::int32_t y, std::int32_t z,
                                               Hood& h) const {
    using S = Stencil<D>;
    using B = BlockShape<D>;
    const bool in_window = hood_in_window<D>(x, y, z);
    const bool in_block =
        static_cast<std::uint32_t>((x & B::kMaskX) - 1) < static_cast<std::uint32_t>(B::kX - 2) &&
        static_cast<std::uint32_t>((y & B::kMaskY) - 1) < static_cast<std::uint32_t>(B::kY - 2) &&
        (D == 2 ||
         static_cast<std::uint32_t>((z & B::kMaskZ) - 1) < static_cast<std::uint32_t>(B::kZ - 2));
    if (!(in_window && in_block)) [[unlikely]] {
      gather_edge<D>(x, y, z, in_window, h);
      return;
    }
    const auto nbx = static_cast<std::size_t>(blocks_.blocks_x());
    const std::size_t b = static_cast<std::size_t>(x >> B::kBitsX) +
                          nbx * static_cast<std::size_t>(y >> B::kBitsY) +
                          (D == 2 ? 0
                                  : nbx * static_cast<std::size_t>(blocks_.blocks_y()) *
                                        static_cast<std::size_t>(z >> B::kBitsZ));
    const std::uint16_t* c = blocks_.pool() + blocks_.table()[b] * kCellsPerBlock<D> +
                             B::offset(x & B::kMaskX, y & B::kMaskY, z & B::kMaskZ);
    Codes<D> ck;
#pragma GCC unroll 27
    for (int k = 0; k < S::kCells; ++k)
      ck.c[k] = c[B::offset(S::dx(k), S::dy(k), S::dz(k))];
    finish(ck, h);
  }
  /// The offset from a vertex to its neighbourhood's cell k (Stencil's numbering).
  [[nodiscard]] std::ptrdiff_t hood_offset(int k) const {
    return hood_offsets_[k];
  }
  /// c(u, v) for the move m from the vertex whose neighbourhood is h.
  [[nodiscard]] double edge(const Hood& h, const Move& m) const {
    if (h.blocked & m.mask)
      return kInf;
    return m.step * (h.c[hood_centre_] + h.c[m.hood]) * 0.5;
  }
  [[nodiscard]] static Vertex neighbour(Vertex u, const Move& m) {
    return neighbour(u, m.offset);
  }
  [[nodiscard]] static Vertex neighbour(Vertex u, std::ptrdiff_t offset) {
    return u + static_cast<Vertex>(offset);  // modulo 2^64: u + offset for a negative offset too
  }

  // ---- costs ----
  [[nodiscard]] double cost_at(Vertex v) const {
    return code_cost_[code(v)];
  }
  [[nodiscard]] std::uint16_t code(Vertex v) const {
    std::int32_t x, y, z;
    decode(v, x, y, z);
    return code_at(x, y, z);
  }
  /// The code of the cell at padded coordinates (x, y, z) of the box: 0 outside the window.
  [[nodiscard]] std::uint16_t code_at(std::int32_t x, std::int32_t y, std::int32_t z) const {
    if (static_cast<std::uint32_t>(x - ox_) >= static_cast<std::uint32_t>(size_x_) ||
        static_cast<std::uint32_t>(y - oy_) >= static_cast<std::uint32_t>(size_y_) ||
        static_cast<std::uint32_t>(z - oz_) >= static_cast<std::uint32_t>(size_z_))
      return 0;
    return blocks_.get(x, y, z);
  }
  /// Whether C(v) >= C_u (see CrossingBound).
  [[nodiscard]] bool heavy(Vertex v) const {
    return heavy_code_[code(v)] != 0;
  }
  /// The least octile distance from the box [lo, hi] (padded coordinates) to a light cell (one
  /// that is passable and costs less than C_u) that is not in `skip` (vertices, sorted); +infinity
  /// when there is none. Work in proportion to the blocks of the box (a uniform block is one
  /// read) plus the cells of the non-uniform blocks nearer than the answer. `room`, when given,
  /// gets the cells of the blocks that may hold a light cell (an upper bound of their number).
  [[nodiscard]] double nearest_light_cell(const Cell& lo, const Cell& hi,
                                          const std::vector<Vertex>& skip,
                                          std::uint64_t* room = nullptr) const;
  /// Whether the cell of code c is light: passable and costing less than C_u.
  [[nodiscard]] bool light_code(std::uint16_t c) const {
    return c != 0 && heavy_code_[c] == 0;
  }
  /// The code store and the cost of each code, read-only, for bounds that summarise the codes
  /// block by block (region_bound.hpp). Cells outside the window must be read as code 0.
  [[nodiscard]] const CodeBlocks& code_blocks() const {
    return blocks_;
  }
  [[nodiscard]] const std::vector<double>& code_costs() const {
    return code_cost_;
  }
  /// The window's sizes (the grid's), in cells.
  [[nodiscard]] std::int32_t size_x() const {
    return size_x_;
  }
  [[nodiscard]] std::int32_t size_y() const {
    return size_y_;
  }
  [[nodiscard]] std::int32_t size_z() const {
    return size_z_;
  }
  [[nodiscard]] std::uint16_t code_for(CellState s, std::int32_t d2) const {
    if (s == CellState::occupied)
      return 0;
    const std::size_t i = d2 == kNoObstacle ? free_code_.size() - 1 : static_cast<std::size_t>(d2);
    return s == CellState::free ? free_code_[i] : unknown_code_[i];
  }

  // ---- updates ----
  // Each of these appends the vertices whose cost changed to `changed` (when `record`) and
  // returns whether a cell lost its block or its weight, after which the crossing bound may
  // overestimate.
  /// A change of occupancy moves the risk of the cells around it; a change between free and
  /// unknown only the cell's own cost.
  [[nodiscard]] Region region_of_change(const Cell& c, CellState before, CellState after) const {
    const bool occupancy = (before == CellState::occupied) != (after == CellState::occupied);
    return Region{CellBox{c, c}, occupancy ? reach() : 0};
  }
  /// How far from an occupied cell its change can move a cost: the robot's clearance (a cell it
  /// blocks) plus the risk radius (the risk from that cell). The risk radius when there is no
  /// robot radius.
  [[nodiscard]] std::int32_t reach() const {
    return params_.risk_radius_cells + clearance_.reach;
  }
  /// The robot's clearance on the current grid (detail/obstacle_distance.hpp).
  [[nodiscard]] const Clearance& clearance() const {
    return clearance_;
  }
  /// Recomputes C(v) around every region: over their bounding box when the regions fill half
  /// of it, else over each half of it (recursively), so that dense clusters are done once each
  /// and scattered regions one by one.
  bool recompute_regions(const OccupancyGrid& grid, const std::vector<Region>& regions,
                         std::vector<Vertex>& changed);
  /// recompute_costs over `region` cut into pieces of at most 2^20 cells, so that the scratch
  /// space of the risk passes stays small for large regions, skipping inert pieces; with
  /// `fine`, pieces holding blocks of unknown rock are cut down to 64 layer blocks.
  bool recompute_costs_in_slabs(const OccupancyGrid& grid, const CellBox& region,
                                std::vector<Vertex>& changed, bool record = true,
                                bool fine = false);
  /// Recomputes C(v) over `region`.
  bool recompute_costs(const OccupancyGrid& grid, const CellBox& region,
                       std::vector<Vertex>& changed, bool record = true);
  /// Whether recomputing `region` would change nothing because it is unknown rock: every grid
  /// block within the risk radius of it uniformly unknown and every layer block over it uniformly
  /// the rock's code. Work in proportion to the blocks, not the cells: a map grown into unknown
  /// space (Planner::grow_to_include) adds millions of such cells.
  [[nodiscard]] bool inert(const OccupancyGrid& grid, const CellBox& region) const;

  /// Whether a cost dropped (or a blocked cell opened) in a recomputation since the last call;
  /// clears the flag. After such a drop the forward bound may overestimate (forward_bound.hpp).
  [[nodiscard]] bool take_lowered() {
    return std::exchange(lowered_, false);
  }

  // ---- map growth ----
  /// Stores code 0 for v (a cell about to enter the window: its old code, the padding's, is then
  /// what a recomputation compares with).
  void clear_code(Vertex v) {
    std::int32_t x, y, z;
    decode(v, x, y, z);
    blocks_.set(x, y, z, 0);
  }
  /// The padded box, in the current layout, of `overlap` (cells of a new map whose cell c is
  /// the current map's cell c + shift).
  [[nodiscard]] CellBox padded_box(const CellBox& overlap, const Cell& shift) const {
    return CellBox{Cell{overlap.lo.x + shift.x + ox_, overlap.lo.y + shift.y + oy_,
                        overlap.lo.z + shift.z + oz_},
                   Cell{overlap.hi.x + shift.x + ox_, overlap.hi.y + shift.y + oy_,
                        overlap.hi.z + shift.z + oz_}};
  }
  /// Reallocates the box as `to`; the codes of the kept cells (`overlap`, new cell coordinates)
  /// move by to.t in padded coordinates. The window's origin is set by place_window.
  void relayout(const Relayout& to, const CellBox& overlap, const Cell& shift);
  /// Puts the window (a grid of geometry `g`) at padded coordinates (x, y, z) of the box.
  void place_window(std::int32_t x, std::int32_t y, std::int32_t z, const GridGeometry& g) {
    ox_ = x;
    oy_ = y;
    oz_ = z;
    size_x_ = g.size_x;
    size_y_ = g.size_y;
    size_z_ = g.size_z;
  }
  /// The padded coordinates of the window's cell (0, 0, 0).
  [[nodiscard]] std::int32_t ox() const {
    return ox_;
  }
  [[nodiscard]] std::int32_t oy() const {
    return oy_;
  }
  [[nodiscard]] std::int32_t oz() const {
    return oz_;
  }

  [[nodiscard]] std::size_t memory_bytes() const {
    return blocks_.memory_bytes() + code_cost_.capacity() * sizeof(double) +
           (free_code_.capacity() + unknown_code_.capacity()) * sizeof(std::uint16_t) +
           scratch_.capacity() * sizeof(std::int32_t) + body_.capacity_bytes();
  }

 private:
  /// Whether the 3 x 3 (x 3) cells around padded coordinates (x, y, z) lie in the window.
  template <int D>
  [[nodiscard]] bool hood_in_window(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return static_cast<std::uint32_t>(x - ox_ - 1) < static_cast<std::uint32_t>(size_x_ - 2) &&
           static_cast<std::uint32_t>(y - oy_ - 1) < static_cast<std::uint32_t>(size_y_ - 2) &&
           (D == 2 ||
            static_cast<std::uint32_t>(z - oz_ - 1) < static_cast<std::uint32_t>(size_z_ - 2));
  }
  template <int D>
  static constexpr std::size_t kCellsPerBlock =
      std::size_t{1} << (BlockShape<D>::kBitsX + BlockShape<D>::kBitsY + BlockShape<D>::kBitsZ);
  /// A neighbourhood's codes, padded to whole 8-code vectors with a code that is not 0.
  template <int D>
  struct Codes {
    static constexpr int kPadded = (Stencil<D>::kCells + 7) / 8 * 8;
    alignas(16) std::uint16_t c[kPadded];
    Codes() {
      for (int k = Stencil<D>::kCells; k < kPadded; ++k)
        c[k] = 1;
    }
  };
  /// The costs of the codes and the blocked bits (bit k: code k is 0). With SSE2 eight codes are
  /// compared at once (a compare, a pack and a move of the sign bits per 16 codes, where the
  /// scalar loop takes five instructions a code: a fifth of a gather).
  template <int D>
  [[gnu::always_inline]] inline void finish(const Codes<D>& ck, Hood& h) const {
    using S = Stencil<D>;
    const double* cost = code_cost_.data();
#pragma GCC unroll 27
    for (int k = 0; k < S::kCells; ++k)
      h.c[k] = cost[ck.c[k]];
#if defined(__SSE2__)
    const __m128i zero = _mm_setzero_si128();
    const auto zeros16 = [&](int k) {  // bits 0..15: codes k..k+15 are 0
      const __m128i lo =
          _mm_cmpeq_epi16(_mm_load_si128(reinterpret_cast<const __m128i*>(ck.c + k)), zero);
      const __m128i hi =
          _mm_cmpeq_epi16(_mm_load_si128(reinterpret_cast<const __m128i*>(ck.c + k + 8)), zero);
      return static_cast<std::uint32_t>(_mm_movemask_epi8(_mm_packs_epi16(lo, hi)));
    };
    std::uint32_t blocked = zeros16(0);
    if constexpr (S::kCells > 16)
      blocked |= zeros16(16) << 16;
#else
    std::uint32_t blocked = 0;
#pragma GCC unroll 27
    for (int k = 0; k < S::kCells; ++k)
      blocked |= static_cast<std::uint32_t>(ck.c[k] == 0) << k;
#endif
    h.blocked = blocked;  // the padding codes are 1: their bits are 0
  }
  /// gather_at() of a vertex whose neighbourhood is not in one block or not in the window
  /// (`in_window`: hood_in_window(), which gather_at() has computed). In the window the cells are
  /// read row by row along x (a row: dy, dz fixed): when the vertex is inside its block along x,
  /// each row's three cells are consecutive in the row's block (one table read per row); on a block
  /// face along x, from the row's block and its neighbour along x. Near the window's sides each
  /// cell's block is looked up, from the blocks and offsets of the three columns, rows and layers
  /// around the vertex (computed once), a cell outside the window reading as code 0. (With the fast
  /// path inline and the row paths, a gather on geb079.bt went from 686 to about 330 instructions;
  /// every cell off the fast path had been read through its own table lookup, clamped and masked.)
  template <int D>
  [[gnu::noinline]] void gather_edge(std::int32_t x, std::int32_t y, std::int32_t z, bool in_window,
                                     Hood& h) const {
    using S = Stencil<D>;
    using B = BlockShape<D>;
    constexpr int kRows = S::kCells / 3;
    constexpr std::size_t kCells = kCellsPerBlock<D>;
    Codes<D> ck;
    const std::uint32_t* table = blocks_.table();
    const std::uint16_t* pool = blocks_.pool();
    const auto nbx = static_cast<std::size_t>(blocks_.blocks_x());
    const auto nbxy = nbx * static_cast<std::size_t>(blocks_.blocks_y());
    if (in_window) {
      const std::int32_t bx = x & B::kMaskX;
      const auto tx = static_cast<std::size_t>(x >> B::kBitsX);
      // Per row (dy, dz): the table index's part and the offset's part of y and z.
      std::size_t ty[3], tz[3] = {0, 0, 0};
      std::uint32_t ly[3], lz[3] = {0, 0, 0};
      for (int d = 0; d < 3; ++d) {
        const std::int32_t ay = y + d - 1;
        ty[d] = nbx * static_cast<std::size_t>(ay >> B::kBitsY);
        ly[d] = static_cast<std::uint32_t>(ay & B::kMaskY) << B::kBitsX;
        if constexpr (D == 3) {
          const std::int32_t az = z + d - 1;
          tz[d] = nbxy * static_cast<std::size_t>(az >> B::kBitsZ);
          lz[d] = static_cast<std::uint32_t>(az & B::kMaskZ) << (B::kBitsX + B::kBitsY);
        }
      }
      const auto row_of = [&](int r, std::size_t& t, std::uint32_t& o) {
        const int j = r % 3, l = D == 2 ? 1 : r / 3;
        t = ty[j] + tz[l];
        o = ly[j] | lz[l];
      };
      if (static_cast<std::uint32_t>(bx - 1) < static_cast<std::uint32_t>(B::kX - 2)) {
#pragma GCC unroll 9
        for (int r = 0; r < kRows; ++r) {
          std::size_t t;
          std::uint32_t o;
          row_of(r, t, o);
          const std::uint16_t* c =
              pool + table[tx + t] * kCells + (o | static_cast<std::uint32_t>(bx));
          ck.c[3 * r] = c[-1];
          ck.c[3 * r + 1] = c[0];
          ck.c[3 * r + 2] = c[1];
        }
      } else {
        // On a block face along x: the row's cell at dx = -1 (bx = 0) or dx = +1 (bx = kMaskX)
        // lies in the next block along x, the other two in the vertex's block column.
        const bool low = bx == 0;
        const std::size_t tn = low ? tx - 1 : tx + 1;  // that block, along x
        const std::uint32_t ln = low ? B::kMaskX : 0;  // its cell's x in it
        const int kn = low ? 0 : 2;                    // that cell's place in the row
        const int k0 = low ? 1 : 0;                    // the first of the other two
        const std::uint32_t l0 = static_cast<std::uint32_t>(bx - 1 + k0);  // its x in the block
#pragma GCC unroll 9
        for (int r = 0; r < kRows; ++r) {
          std::size_t t;
          std::uint32_t o;
          row_of(r, t, o);
          const std::uint16_t* c = pool + table[tx + t] * kCells + (o | l0);
          ck.c[3 * r + k0] = c[0];
          ck.c[3 * r + k0 + 1] = c[1];
          ck.c[3 * r + kn] = pool[table[tn + t] * kCells + (o | ln)];
        }
      }
    } else {
      // Per axis and step d in {-1, 0, 1}: the table index's part, the offset's part, and
      // whether the cell is in the window (a coordinate outside the box is clamped into it:
      // its cell reads 0 anyway).
      std::size_t tx[3], ty[3], tz[3] = {0, 0, 0};
      std::uint32_t lx[3], ly[3], lz[3] = {0, 0, 0};
      std::uint16_t vx[3], vy[3], vz[3] = {0xFFFF, 0xFFFF, 0xFFFF};
      for (int d = 0; d < 3; ++d) {
        const std::int32_t ax = std::clamp(x + d - 1, 0, px_ - 1);
        const std::int32_t ay = std::clamp(y + d - 1, 0, py_ - 1);
        tx[d] = static_cast<std::size_t>(ax >> B::kBitsX);
        ty[d] = nbx * static_cast<std::size_t>(ay >> B::kBitsY);
        lx[d] = static_cast<std::uint32_t>(ax & B::kMaskX);
        ly[d] = static_cast<std::uint32_t>(ay & B::kMaskY) << B::kBitsX;
        vx[d] = static_cast<std::uint32_t>(x + d - 1 - ox_) < static_cast<std::uint32_t>(size_x_)
                    ? 0xFFFF
                    : 0;
        vy[d] = static_cast<std::uint32_t>(y + d - 1 - oy_) < static_cast<std::uint32_t>(size_y_)
                    ? 0xFFFF
                    : 0;
        if constexpr (D == 3) {
          const std::int32_t az = std::clamp(z + d - 1, 0, pz_ - 1);
          tz[d] = nbxy * static_cast<std::size_t>(az >> B::kBitsZ);
          lz[d] = static_cast<std::uint32_t>(az & B::kMaskZ) << (B::kBitsX + B::kBitsY);
          vz[d] = static_cast<std::uint32_t>(z + d - 1 - oz_) < static_cast<std::uint32_t>(size_z_)
                      ? 0xFFFF
                      : 0;
        }
      }
#pragma GCC unroll 27
      for (int k = 0; k < S::kCells; ++k) {
        const int i = S::dx(k) + 1, j = S::dy(k) + 1, l = S::dz(k) + 1;
        const std::size_t slot = table[tx[i] + ty[j] + tz[l]];
        ck.c[k] = pool[slot * kCells + (lx[i] | ly[j] | lz[l])] & vx[i] & vy[j] & vz[l];
      }
    }
    finish(ck, h);
  }
  /// recompute_regions over boxes already grown and clipped (none empty).
  bool recompute_boxes(const OccupancyGrid& grid, std::vector<CellBox> boxes,
                       std::vector<Vertex>& changed);
  /// Whether layer block b uniformly holds unknown rock out of reach of any risk.
  [[nodiscard]] bool rock_block(std::size_t b) const;
  /// Whether a layer block over `region` (cells of the window) is rock_block.
  [[nodiscard]] bool holds_rock_block(const CellBox& region) const;
  /// Whether f(b) holds for a layer block b over `region` (cells of the window).
  template <class F>
  [[nodiscard]] bool any_layer_block(const CellBox& region, F&& f) const {
    const int lx = blocks_.bits_x(), ly = blocks_.bits_y(), lz = blocks_.bits_z();
    const Cell lo{region.lo.x + ox_, region.lo.y + oy_, region.lo.z + oz_};
    const Cell hi{region.hi.x + ox_, region.hi.y + oy_, region.hi.z + oz_};
    for (std::int32_t kz = lo.z >> lz; kz <= hi.z >> lz; ++kz) {
      for (std::int32_t ky = lo.y >> ly; ky <= hi.y >> ly; ++ky) {
        for (std::int32_t kx = lo.x >> lx; kx <= hi.x >> lx; ++kx) {
          if (f(blocks_.block_index(kx, ky, kz)))
            return true;
        }
      }
    }
    return false;
  }
  /// The code tables of the current parameters.
  void make_codes();
  /// The moves and neighbourhood offsets of the current box sizes.
  void make_moves();
  /// By block of blocks_: 1 for a block holding a known cell (free or occupied) of `grid` or
  /// within reach() of one (in whole blocks), 0 for one of unknown space out of reach.
  [[nodiscard]] std::vector<std::uint8_t> active_blocks(const OccupancyGrid& grid) const;

  CostParams params_;
  std::int32_t px_ = 0, py_ = 0, pz_ = 0;              // sizes of the padded box
  FastDivisor div_px_, div_py_;                        // by px_ and py_ (decode)
  std::int32_t ox_ = 1, oy_ = 1, oz_ = 0;              // padded coordinates of cell (0, 0, 0)
  std::int32_t size_x_ = 0, size_y_ = 0, size_z_ = 0;  // the window (the grid's sizes)
  std::int32_t pad_z_ = 0;                             // 1 in 3D, 0 in 2D
  std::vector<Move> moves_;
  std::array<std::ptrdiff_t, 27> hood_offsets_{};  // 9 or 27: cell k of Stencil
  int hood_centre_ = 4;
  // C(v) = code_cost_[code_[v]]. A cell's cost is a function of its state and of its squared
  // obstacle distance d2 (in [1, 3 r^2], or none), so the layer stores a 16-bit code of that
  // pair; pairs with equal costs share a code, so a code changes exactly when the cost does.
  // Code 0 is +infinity: occupied and padding cells, and the cells the robot's radius blocks (a
  // cell of code 0 whose state is not occupied lies in that blocked zone: no array of its own).
  // The codes of the box, in blocks (code_blocks.hpp). Only the window's are read: every cell
  // outside it reads as code 0 (code_at), whatever is stored there.
  CodeBlocks blocks_;
  std::vector<double> code_cost_;
  std::vector<std::uint16_t> free_code_, unknown_code_;  // by d2, the last entry for "none"
  std::vector<std::uint8_t> heavy_code_;  // 1 for codes costing at least C_u (see CrossingBound)
  std::vector<std::int32_t> scratch_;
  BodyScratch body_;      // the blocked cells of a recomputation (robot radius only)
  Clearance clearance_;   // the robot's radius in cells of the grid
  bool lowered_ = false;  // see take_lowered
};

}  // namespace dsp::detail
