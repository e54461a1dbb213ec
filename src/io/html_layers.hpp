// The layers of the HTML page (dsp/io/html.hpp): which blocks of cells are drawn as cubes, kept
// up to date as cells change. Private to dsp::io.
//
// Everything here follows the grid's block storage (dsp/block_array.hpp), as the planner does:
// the summaries of a map at each block size are BlockArrays themselves, built block by block, so
// that a uniform block of the grid (unknown rock, open free space) costs a table entry and a
// look at its neighbours' entries, not a pass over its cells; and no array spans the cells of the
// box. Work and memory follow the mapped volume.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "dsp/block_array.hpp"
#include "dsp/cost_model.hpp"
#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"

namespace dsp::io::detail {

enum class LayerKind { occupied, risk, unknown };

/// A block whose value changed: (block index, new value; 0 = no longer drawn).
using BlockChange = std::pair<std::uint64_t, std::uint8_t>;

/// Flags of a block of cells: whether it holds an occupied cell, a free cell.
inline constexpr std::uint8_t kHasOccupied = 1;
inline constexpr std::uint8_t kHasFree = 2;

/// The summaries of one map at block sizes 1, 2, 4, ... (level L: blocks of 2^L cells a side,
/// 2^L x 2^L x 1 on a 2D grid; a block holds the cells [b*i, b*i + b) x ... of the grid): for each
/// block the OR of its cells' flags (kHasOccupied, kHasFree), and the largest risk byte
/// (risk_byte()) of its free cells. Level 0 is built from the grid's storage blocks, each level
/// from the one below; levels are built when first asked for. The grid must outlive the pyramid
/// and stay unchanged.
class LayerPyramid {
 public:
  /// `risk`: whether risk() will be asked for (it needs params valid).
  LayerPyramid(const OccupancyGrid& grid, const CostParams& params, bool risk);

  [[nodiscard]] const BlockArray<std::uint8_t>& flags(int level);
  [[nodiscard]] const BlockArray<std::uint8_t>& risk(int level);
  [[nodiscard]] const GridGeometry& geometry() const { return grid_->geometry(); }

 private:
  void build_risk_level0();

  const OccupancyGrid* grid_;
  CostParams params_;
  bool risk_on_;
  std::vector<BlockArray<std::uint8_t>> flags_;
  std::vector<BlockArray<std::uint8_t>> risk_;
};

/// The number of blocks a layer of `kind` draws at level `level` (the rules of html.hpp).
[[nodiscard]] std::size_t drawn_count(LayerKind kind, LayerPyramid& pyramid, int level);

/// The blocks of one layer at one block size b = 2^level and the value of each drawn block: 1
/// for occupied and unknown blocks, the risk byte for risk blocks; 0 for blocks not drawn. The
/// rules are those of html.hpp.
class BlockLayer {
 public:
  /// The layer of the pyramid's map at block size 2^level.
  BlockLayer(LayerKind kind, LayerPyramid& pyramid, int level, const CostParams& params);

  /// Recomputes every block that a change of the cells in the box [lo, hi) (exclusive, inside
  /// the grid) can affect, given the grid after the change. Appends the blocks whose value
  /// changed to `changes` (when not null), in increasing block index. Work in proportion to the
  /// box (grown by the risk radius for a risk layer), not to the grid.
  void update(const OccupancyGrid& grid, const Cell& lo, const Cell& hi,
              std::vector<BlockChange>* changes);

  [[nodiscard]] std::size_t count() const { return count_; }
  /// The drawn blocks, in increasing index.
  [[nodiscard]] std::vector<BlockChange> entries() const;
  [[nodiscard]] std::int32_t block() const { return block_; }
  [[nodiscard]] std::int32_t nx() const { return nx_; }
  [[nodiscard]] std::int32_t ny() const { return ny_; }
  [[nodiscard]] std::int32_t nz() const { return nz_; }

 private:
  void update_states(const OccupancyGrid& grid, const Cell& blo, const Cell& bhi);
  void update_risk(const OccupancyGrid& grid, const Cell& lo, const Cell& hi,
                   std::vector<BlockChange>* changes);
  void set_value(std::int32_t i, std::int32_t j, std::int32_t k, std::uint8_t v,
                 std::vector<BlockChange>* changes);
  [[nodiscard]] std::uint64_t index(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return static_cast<std::uint64_t>(x) +
           static_cast<std::uint64_t>(nx_) *
               (static_cast<std::uint64_t>(y) +
                static_cast<std::uint64_t>(ny_) * static_cast<std::uint64_t>(z));
  }

  LayerKind kind_;
  GridGeometry geometry_;
  std::int32_t block_;
  CostParams params_;
  std::int32_t nx_, ny_, nz_;
  BlockArray<std::uint8_t> state_;  ///< occupied and unknown layers: the level's flags
  BlockArray<std::uint8_t> value_;  ///< the drawn value of each block
  std::size_t count_ = 0;
};

/// The risk byte of a free cell whose obstacle_distance_sq is d2: 0 without risk, else
/// t = C_r / (C_u / 2) in [0, 1] as ceil(255 t), at least 1.
[[nodiscard]] std::uint8_t risk_byte(std::int32_t d2, const CostParams& params);

}  // namespace dsp::io::detail
