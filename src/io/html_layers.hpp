// The layers of the HTML page (dsp/io/html.hpp): which blocks of cells are drawn as cubes, kept
// up to date as cells change. Private to dsp::io.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"

namespace dsp::io::detail {

/// `blocked`: the robot radius's blocked zone, drawn by the occupied layer's rule from a grid in
/// which exactly the zone's cells are occupied (write_html makes it).
enum class LayerKind { occupied, risk, unknown, blocked };

/// A block whose value changed: (block index, new value; 0 = no longer drawn).
using BlockChange = std::pair<std::uint32_t, std::uint8_t>;

/// The blocks of one layer at one block size b (a block holds the cells
/// [b*i, b*i + b) x [b*j, b*j + b) x [b*k, b*k + b) of the grid; on a 2D grid b x b x 1) and the
/// value of each drawn block: 1 for occupied and unknown blocks, the risk byte
/// (risk_byte()) for risk blocks; 0 for blocks not drawn. The rules are those of html.hpp.
class BlockLayer {
 public:
  BlockLayer(LayerKind kind, const GridGeometry& geometry, std::int32_t block,
             const CostParams& params);

  /// Recomputes every block that a change of the cells in the box [lo, hi) (exclusive, inside
  /// the grid) can affect, given the grid after the change. Appends the blocks whose value
  /// changed to `changes` (when not null), in increasing block index. `full_d2` may hold
  /// obstacle_distance_sq(grid, r) of the whole grid, used by a risk layer when the box is the
  /// whole grid.
  void update(const OccupancyGrid& grid, const Cell& lo, const Cell& hi,
              std::vector<BlockChange>* changes,
              const std::vector<std::int32_t>* full_d2 = nullptr);
  /// update() over the whole grid.
  void compute(const OccupancyGrid& grid, const std::vector<std::int32_t>* full_d2 = nullptr);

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
                   std::vector<BlockChange>* changes, const std::vector<std::int32_t>* full_d2);
  void set_value(std::size_t b, std::uint8_t v, std::vector<BlockChange>* changes);
  [[nodiscard]] std::size_t index(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(nx_) *
               (static_cast<std::size_t>(y) +
                static_cast<std::size_t>(ny_) * static_cast<std::size_t>(z));
  }

  LayerKind kind_;
  GridGeometry geometry_;
  std::int32_t block_;
  CostParams params_;
  std::int32_t nx_, ny_, nz_;
  std::vector<std::uint8_t> state_;  ///< occupied and unknown layers: kHasOccupied | kHasFree
  std::vector<std::uint8_t> value_;
  std::size_t count_ = 0;
};

/// The risk byte of a free cell whose obstacle_distance_sq is d2: 0 without risk, else
/// t = C_r / (C_u / 2) in [0, 1] as ceil(255 t), at least 1.
[[nodiscard]] std::uint8_t risk_byte(std::int32_t d2, const CostParams& params);

}  // namespace dsp::io::detail
