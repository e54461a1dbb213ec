// Map readers. Every reader returns the grid or a one-line error naming the file; none throws
// on bad input and none prints.
#pragma once

#include <cstdint>
#include <string>

#include "dsp/grid.hpp"
#include "dsp/io/result.hpp"

namespace dsp::io {

/// Limits a reader applies before it allocates anything.
struct ReadOptions {
  /// Largest grid a reader agrees to build, in bytes. For the text and image formats a byte per
  /// cell of the declared size: a header declaring more is refused before allocation, with an
  /// error that says how many cells and bytes the map would need and what the limit is. For an
  /// OctoMap (a file or a message) what its blocks need (dsp/block_array.hpp): the block table of
  /// the bounding box, then, from the first pass over the tree, an upper bound of the blocks its
  /// leaves give storage of their own; either above the limit is refused before the cells are
  /// written, with an error giving the bytes. The 0.1 m mine of BENCHMARKS.md (a
  /// box of 7.5 G voxels, 1.4% known) needs up to 141 MB.
  std::uint64_t max_grid_bytes = std::uint64_t{1} << 31;
};

/// Chooses the reader by file extension (case-insensitive): .map, .3dmap, .yaml/.yml, .bt/.ot.
/// Any other extension is an error that lists the supported ones.
[[nodiscard]] Result<OccupancyGrid> read_map(const std::string& path,
                                             const ReadOptions& options = {});

/// Moving AI 2D `.map`: `.`, `G`, `S`, `W` free; `@`, `O`, `T` occupied; `?` unknown (a dsp
/// extension, for maps with unmapped space); LF or CRLF line ends.
/// Cell (x, y) = (column, row from the top); resolution 1 m, origin (0, 0, 0).
[[nodiscard]] Result<OccupancyGrid> read_movingai_map(const std::string& path,
                                                      const ReadOptions& options = {});

/// Moving AI / Warframe 3D `.3dmap`: header `voxel X Y Z`, then one `x y z` line per occupied
/// voxel; all other voxels free. Resolution 1 m, origin (0, 0, 0).
[[nodiscard]] Result<OccupancyGrid> read_movingai_3dmap(const std::string& path,
                                                        const ReadOptions& options = {});

/// ROS map_server `.yaml` + its `.pgm` image (P5 or P2), trinary interpretation:
/// p = (255 - pixel) / 255 (pixel / 255 with negate: 1); p > occupied_thresh occupied,
/// p < free_thresh free, otherwise unknown. Cell (x, y) as in nav_msgs/OccupancyGrid (y = 0 is the
/// image's bottom row); origin from the yaml (its yaw must be 0).
[[nodiscard]] Result<OccupancyGrid> read_ros_map(const std::string& yaml_path,
                                                 const ReadOptions& options = {});

/// OctoMap `.bt` (binary) or `.ot` (full: OcTree, ColorOcTree, OcTreeStamped) file, decoded by
/// dsp (no liboctomap; the grid liboctomap 1.9 would give): occupied leaves occupied, other known
/// leaves free, everything absent unknown; pruned inner leaves cover all their voxels. The grid
/// spans the tree's metric bounding box at the tree's resolution; cell (i, j, k) is the voxel
/// whose OcTreeKey is key(bounding-box minimum) + (i, j, k). Costs the file's bytes and the grid,
/// two passes over the node stream. decode_octomap_message() (dsp/io/octomap_message.hpp) reads
/// the same streams from memory.
[[nodiscard]] Result<OccupancyGrid> read_octomap(const std::string& path,
                                                 const ReadOptions& options = {});

}  // namespace dsp::io
