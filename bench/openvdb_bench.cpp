// dsp's block storage (include/dsp/block_array.hpp) against OpenVDB's trees on the same maps
// (the grid storage chosen by measurement: docs/design/block-storage.md). In one process, per
// OctoMap `.bt`:
//
//  - occupancy: dsp's grid (read_octomap) and OpenVDB trees of uint8 states (background
//    unknown), both built from the same list of octree leaves (liboctomap's, collected untimed):
//    OccupancyGrid::fill per leaf against Tree::fill per leaf (the accessor's setValueOn for a
//    leaf of one voxel), then Tree::prune. Checked equal to read_octomap's grid, cell by cell.
//  - cost codes: the planner's cost layer (src/detail/cost_layer.hpp, CostParams{} defaults),
//    copied block by block into a BlockArray<uint16_t> of the layer's box and blocks (uniform
//    blocks shared, others pasted) and into OpenVDB trees (background the unknown rock's code;
//    a uniform block another value a tile of a leaf's size, others a leaf written through its
//    buffer; then Tree::prune). The window's codes only: the padding reads as rock in both copies.
//
// Measured: build time (the storage from its source, medians of --rounds), memory
// (BlockArray::memory_bytes: table + used pool; OpenVDB Tree::memUsage), and the search's access
// pattern: for each vertex of a breadth-first flood over free cells (26-connected, from the first
// free cell in linear order whose 3 x 3 x 3 neighbourhood lies in the grid; the flood restarts
// from the next such cell when a component is exhausted, up to --vertices), all 27 values of its
// neighbourhood read and summed; the same vertices shuffled (fixed seed) for the random order.
// Every variant of one storage must give the same sum (else exit status 1). Variants alternate
// within each round, the starting one rotating; ns per neighbourhood, median of the rounds.
//
//   dsp_openvdb_bench [--vertices N] [--rounds R] map.bt...
#include <octomap/OcTree.h>
#include <openvdb/openvdb.h>
#include <openvdb/tree/LeafNode.h>
#include <openvdb/tree/Tree.h>
#include <openvdb/tree/ValueAccessor.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "detail/cost_layer.hpp"
#include "dsp/block_array.hpp"
#include "dsp/grid.hpp"
#include "dsp/io/map_reader.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using dsp::BlockArray;
using dsp::CellState;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

double mb(std::uint64_t bytes) {
  return static_cast<double>(bytes) / 1e6;
}

template <class T, int L2, int L1>
using VdbTree = typename openvdb::tree::Tree4<T, L2, L1, 3>::Type;  // leaves of 8^3, as dsp's

struct P {
  std::int32_t x, y, z;
};

// ---- building ----

/// An octree leaf: the box of `side` cells from corner (grid cells), its state.
struct Leaf {
  std::int32_t x, y, z, side;
  CellState state;
};

/// The leaves of the tree in `path` in the cells of dsp's grid `geo` (liboctomap, untimed).
std::vector<Leaf> octree_leaves(const std::string& path, const dsp::GridGeometry& geo) {
  octomap::OcTree tree(0.1);
  if (!tree.readBinary(path))
    return {};
  const double res = tree.getResolution();
  const octomap::OcTreeKey lo = tree.coordToKey(
      geo.origin_m.x + 0.5 * res, geo.origin_m.y + 0.5 * res, geo.origin_m.z + 0.5 * res);
  std::vector<Leaf> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const octomap::OcTreeKey key = it.getIndexKey();
    out.push_back(
        Leaf{static_cast<std::int32_t>(key[0]) - lo[0], static_cast<std::int32_t>(key[1]) - lo[1],
             static_cast<std::int32_t>(key[2]) - lo[2], std::int32_t{1} << (16 - it.getDepth()),
             tree.isNodeOccupied(*it) ? CellState::occupied : CellState::free});
  }
  return out;
}

dsp::OccupancyGrid dsp_from_leaves(const dsp::GridGeometry& geo, const std::vector<Leaf>& leaves) {
  dsp::OccupancyGrid grid(geo, CellState::unknown);
  for (const Leaf& l : leaves) {
    grid.fill(dsp::Cell{l.x, l.y, l.z},
              dsp::Cell{l.x + l.side - 1, l.y + l.side - 1, l.z + l.side - 1}, l.state);
  }
  return grid;
}

template <class TreeT>
void vdb_from_leaves(TreeT& tree, const std::vector<Leaf>& leaves) {
  openvdb::tree::ValueAccessor<TreeT> acc(tree);
  for (const Leaf& l : leaves) {
    const auto v = static_cast<std::uint8_t>(l.state);
    if (l.side == 1) {
      acc.setValueOn(openvdb::Coord(l.x, l.y, l.z), v);
    } else {
      tree.fill(
          openvdb::CoordBBox(l.x, l.y, l.z, l.x + l.side - 1, l.y + l.side - 1, l.z + l.side - 1),
          v, true);
      acc.clear();  // fill may have replaced the nodes the accessor caches
    }
  }
  tree.prune();
}

/// A block-by-block copy of `src` (blocks of 8^3 in both: dsp's block (kx, ky, kz) is the VDB
/// leaf at origin 8 (kx, ky, kz)).
template <class TreeT, class In>
void vdb_from_blocks(TreeT& tree, const BlockArray<In>& src) {
  using T = typename TreeT::ValueType;
  const T background = tree.background();
  openvdb::tree::ValueAccessor<TreeT> acc(tree);
  for (std::int32_t kz = 0; kz < src.blocks_z(); ++kz) {
    for (std::int32_t ky = 0; ky < src.blocks_y(); ++ky) {
      for (std::int32_t kx = 0; kx < src.blocks_x(); ++kx) {
        const std::size_t b = src.block_index(kx, ky, kz);
        const In* d = src.block_data(b);
        const openvdb::Coord o(8 * kx, 8 * ky, 8 * kz);
        if (src.uniform(b)) {
          if (static_cast<T>(d[0]) != background)
            acc.addTile(1, o, static_cast<T>(d[0]), true);
          continue;
        }
        auto* leaf = acc.touchLeaf(o);
        T* buf = leaf->buffer().data();
        for (int z = 0; z < 8; ++z) {
          for (int y = 0; y < 8; ++y) {
            for (int x = 0; x < 8; ++x)
              buf[(x << 6) | (y << 3) | z] = static_cast<T>(d[x | (y << 3) | (z << 6)]);
          }
        }
        leaf->setValuesOn();
      }
    }
  }
  tree.prune();
}

/// The same copy into a BlockArray of the same box, with its public writes (values cast to Out).
template <class Out, class In>
BlockArray<Out> dsp_from_blocks(const BlockArray<In>& src, Out background) {
  BlockArray<Out> out;
  out.reset(src.size_x(), src.size_y(), src.size_z(), background);
  out.reserve(src.own_blocks());
  Out brick[512];
  for (std::int32_t kz = 0; kz < src.blocks_z(); ++kz) {
    for (std::int32_t ky = 0; ky < src.blocks_y(); ++ky) {
      for (std::int32_t kx = 0; kx < src.blocks_x(); ++kx) {
        const std::size_t b = src.block_index(kx, ky, kz);
        const In* d = src.block_data(b);
        // A block of one value shares a slot, also when src gave it one of its own (as
        // Tree::prune makes such leaves tiles).
        if (src.uniform(b) || std::all_of(d, d + 512, [&](In x) { return x == d[0]; })) {
          if (static_cast<Out>(d[0]) != background)
            out.fill_blocks(kx, ky, kz, kx, ky, kz, static_cast<Out>(d[0]));
          continue;
        }
        if constexpr (std::is_same_v<In, Out>) {
          out.paste_brick(8 * kx, 8 * ky, 8 * kz, d);
        } else {
          for (int i = 0; i < 512; ++i)
            brick[i] = static_cast<Out>(d[i]);
          out.paste_brick(8 * kx, 8 * ky, 8 * kz, brick);
        }
      }
    }
  }
  return out;
}

// ---- the flood ----

/// Up to n free cells with their 3 x 3 x 3 neighbourhood in the grid, in breadth-first order.
std::vector<P> flood(const dsp::OccupancyGrid& grid, std::size_t n) {
  const dsp::GridGeometry& g = grid.geometry();
  const auto ok = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
    return x >= 1 && y >= 1 && z >= 1 && x < g.size_x - 1 && y < g.size_y - 1 && z < g.size_z - 1 &&
           grid.at(dsp::Cell{x, y, z}) == CellState::free;
  };
  const auto index = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(g.size_x) *
               (static_cast<std::size_t>(y) + static_cast<std::size_t>(g.size_y) * z);
  };
  std::vector<bool> seen(g.cell_count(), false);
  std::vector<P> out;
  out.reserve(n);
  for (std::int32_t z = 1; z < g.size_z - 1 && out.size() < n; ++z) {
    for (std::int32_t y = 1; y < g.size_y - 1 && out.size() < n; ++y) {
      for (std::int32_t x = 1; x < g.size_x - 1 && out.size() < n; ++x) {
        if (seen[index(x, y, z)] || !ok(x, y, z))
          continue;
        std::size_t head = out.size();
        seen[index(x, y, z)] = true;
        out.push_back(P{x, y, z});
        while (head < out.size() && out.size() < n) {
          const P u = out[head++];
          for (int dz = -1; dz <= 1; ++dz) {
            for (int dy = -1; dy <= 1; ++dy) {
              for (int dx = -1; dx <= 1; ++dx) {
                const std::int32_t vx = u.x + dx, vy = u.y + dy, vz = u.z + dz;
                if (out.size() >= n || seen[index(vx, vy, vz)] || !ok(vx, vy, vz))
                  continue;
                seen[index(vx, vy, vz)] = true;
                out.push_back(P{vx, vy, vz});
              }
            }
          }
        }
      }
    }
  }
  return out;
}

// ---- the 27 reads ----

/// BlockArray::get of each of the 27 cells.
template <class T>
std::uint64_t dsp_get(const BlockArray<T>& a, const std::vector<P>& vs) {
  std::uint64_t s = 0;
  for (const P& v : vs) {
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx)
          s += static_cast<std::uint32_t>(a.get(v.x + dx, v.y + dy, v.z + dz));
      }
    }
  }
  return s;
}

/// The search's gather (CostLayer::gather_at's reads, without its window tests: the vertices'
/// neighbourhoods lie inside): fixed offsets when the 27 cells are in one block, else the
/// blocks and offsets of the three columns, rows and layers, once per vertex.
template <class T>
std::uint64_t dsp_gather(const BlockArray<T>& a, const std::vector<P>& vs) {
  const std::uint32_t* table = a.table();
  const T* pool = a.pool();
  const auto nbx = static_cast<std::size_t>(a.blocks_x());
  const std::size_t nbxy = nbx * static_cast<std::size_t>(a.blocks_y());
  std::uint64_t s = 0;
  for (const P& v : vs) {
    std::uint32_t sum = 0;
    if (static_cast<std::uint32_t>((v.x & 7) - 1) < 6u &&
        static_cast<std::uint32_t>((v.y & 7) - 1) < 6u &&
        static_cast<std::uint32_t>((v.z & 7) - 1) < 6u) {
      const T* c = a.block_data(a.block_of(v.x, v.y, v.z)) + a.offset_of(v.x, v.y, v.z);
#pragma GCC unroll 27
      for (int k = 0; k < 27; ++k)
        sum += static_cast<std::uint32_t>(c[(k % 3 - 1) + 8 * (k / 3 % 3 - 1) + 64 * (k / 9 - 1)]);
    } else {
      std::size_t tx[3], ty[3], tz[3];
      std::uint32_t lx[3], ly[3], lz[3];
      for (int d = 0; d < 3; ++d) {
        const std::int32_t ax = v.x + d - 1, ay = v.y + d - 1, az = v.z + d - 1;
        tx[d] = static_cast<std::size_t>(ax >> 3);
        ty[d] = nbx * static_cast<std::size_t>(ay >> 3);
        tz[d] = nbxy * static_cast<std::size_t>(az >> 3);
        lx[d] = static_cast<std::uint32_t>(ax & 7);
        ly[d] = static_cast<std::uint32_t>(ay & 7) << 3;
        lz[d] = static_cast<std::uint32_t>(az & 7) << 6;
      }
#pragma GCC unroll 27
      for (int k = 0; k < 27; ++k) {
        const int i = k % 3, j = k / 3 % 3, l = k / 9;
        const std::size_t slot = table[tx[i] + ty[j] + tz[l]];
        sum += static_cast<std::uint32_t>(pool[slot * 512 + (lx[i] | ly[j] | lz[l])]);
      }
    }
    s += sum;
  }
  return s;
}

/// Tree::getValue (no accessor: from the root every time).
template <class TreeT>
std::uint64_t vdb_tree(const TreeT& tree, const std::vector<P>& vs) {
  std::uint64_t s = 0;
  for (const P& v : vs) {
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx)
          s += tree.getValue(openvdb::Coord(v.x + dx, v.y + dy, v.z + dz));
      }
    }
  }
  return s;
}

/// A const ValueAccessor per vertex (fresh: nothing cached from the previous vertex). Safe
/// accessors (the default) register with the tree on construction; unsafe ones do not.
template <class TreeT, bool kSafe>
std::uint64_t vdb_fresh(const TreeT& tree, const std::vector<P>& vs) {
  std::uint64_t s = 0;
  for (const P& v : vs) {
    openvdb::tree::ValueAccessor<const TreeT, kSafe> acc(tree);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx)
          s += acc.getValue(openvdb::Coord(v.x + dx, v.y + dy, v.z + dz));
      }
    }
  }
  return s;
}

/// One const accessor kept across the vertices that caches the leaf level only
/// (ValueAccessor1: a miss goes to the root).
template <class TreeT>
std::uint64_t vdb_acc1(const TreeT& tree, const std::vector<P>& vs) {
  openvdb::tree::ValueAccessor1<const TreeT, true, 0> acc(tree);
  std::uint64_t s = 0;
  for (const P& v : vs) {
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx)
          s += acc.getValue(openvdb::Coord(v.x + dx, v.y + dy, v.z + dz));
      }
    }
  }
  return s;
}

/// One const ValueAccessor kept across the vertices.
template <class TreeT>
std::uint64_t vdb_acc(const TreeT& tree, const std::vector<P>& vs) {
  openvdb::tree::ValueAccessor<const TreeT> acc(tree);
  std::uint64_t s = 0;
  for (const P& v : vs) {
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx)
          s += acc.getValue(openvdb::Coord(v.x + dx, v.y + dy, v.z + dz));
      }
    }
  }
  return s;
}

/// dsp's gather done with OpenVDB, into ck (hood cell k = (dx + 1) + 3 (dy + 1) + 9 (dz + 1)):
/// when the 27 cells are in one leaf's box, the leaf (probeConstLeaf through the kept accessor)
/// read at fixed offsets, or its tile's value 27 times. Else, without kLeaves, the accessor's
/// getValue per cell; with kLeaves, dsp's border path: each of the (up to 8) leaf boxes the
/// cells fall in probed once, a tile read as its value, then each cell read from its leaf.
template <bool kLeaves, class Acc, class T>
void vdb_gather(Acc& acc, const P& v, T* ck) {
  using LeafT = typename Acc::TreeType::LeafNodeType;
  const openvdb::Coord c(v.x, v.y, v.z);
  if (static_cast<std::uint32_t>((v.x & 7) - 1) < 6u &&
      static_cast<std::uint32_t>((v.y & 7) - 1) < 6u &&
      static_cast<std::uint32_t>((v.z & 7) - 1) < 6u) {
    if (const LeafT* leaf = acc.probeConstLeaf(c)) {
      const T* p = leaf->buffer().data() + LeafT::coordToOffset(c);
#pragma GCC unroll 27
      for (int k = 0; k < 27; ++k)
        ck[k] = p[64 * (k % 3 - 1) + 8 * (k / 3 % 3 - 1) + (k / 9 - 1)];
    } else {
      const T value = acc.getValue(c);
      for (int k = 0; k < 27; ++k)
        ck[k] = value;
    }
    return;
  }
  if constexpr (!kLeaves) {
#pragma GCC unroll 27
    for (int k = 0; k < 27; ++k)
      ck[k] = acc.getValue(openvdb::Coord(v.x + k % 3 - 1, v.y + k / 3 % 3 - 1, v.z + k / 9 - 1));
  } else {
    // Per axis and step d: which of the two leaf boxes (0: the one of the cell at d = 0), and
    // the offset's part (VDB's leaves: z fastest).
    const std::int32_t lo[3] = {(v.x - 1) >> 3, (v.y - 1) >> 3, (v.z - 1) >> 3};
    const std::int32_t q[3] = {v.x, v.y, v.z};
    std::uint32_t h[3][3], off[3][3];
    for (int a = 0; a < 3; ++a) {
      for (int d = 0; d < 3; ++d) {
        const std::int32_t w = q[a] + d - 1;
        h[a][d] = static_cast<std::uint32_t>((w >> 3) - lo[a]);
        off[a][d] = static_cast<std::uint32_t>(w & 7) << (3 * (2 - a));
      }
    }
    const T* base[8];
    std::uint32_t mask[8];
    T tile[8];
    for (std::uint32_t hz = 0; hz <= h[2][2]; ++hz) {
      for (std::uint32_t hy = 0; hy <= h[1][2]; ++hy) {
        for (std::uint32_t hx = 0; hx <= h[0][2]; ++hx) {
          const std::uint32_t i = hx + 2 * hy + 4 * hz;
          const openvdb::Coord o(8 * (lo[0] + static_cast<std::int32_t>(hx)),
                                 8 * (lo[1] + static_cast<std::int32_t>(hy)),
                                 8 * (lo[2] + static_cast<std::int32_t>(hz)));
          if (const LeafT* leaf = acc.probeConstLeaf(o)) {
            base[i] = leaf->buffer().data();
            mask[i] = 511;
          } else {
            tile[i] = acc.getValue(o);
            base[i] = &tile[i];
            mask[i] = 0;
          }
        }
      }
    }
#pragma GCC unroll 27
    for (int k = 0; k < 27; ++k) {
      const int x = k % 3, y = k / 3 % 3, z = k / 9;
      const std::uint32_t i = h[0][x] + 2 * h[1][y] + 4 * h[2][z];
      ck[k] = base[i][(off[0][x] | off[1][y] | off[2][z]) & mask[i]];
    }
  }
}

template <bool kLeaves, class TreeT>
std::uint64_t vdb_leaf(const TreeT& tree, const std::vector<P>& vs) {
  openvdb::tree::ValueAccessor<const TreeT> acc(tree);
  typename TreeT::ValueType ck[27];
  std::uint64_t s = 0;
  for (const P& v : vs) {
    vdb_gather<kLeaves>(acc, v, ck);
    std::uint32_t sum = 0;
    for (int k = 0; k < 27; ++k)
      sum += ck[k];
    s += sum;
  }
  return s;
}

// ---- the cost layer's hood (codes to costs and the blocked mask, as the search loads it) ----

double hood_sum(const dsp::detail::Hood& h) {
  double s = 0.0;
  for (int k = 0; k < 27; ++k)
    s += h.c[k] == dsp::detail::CostLayer::kInf ? 0.0 : h.c[k];
  return s + static_cast<double>(std::popcount(h.blocked));
}

/// The planner's own CostLayer::gather_at<3> (with its window tests).
double layer_hood(const dsp::detail::CostLayer& layer, const std::vector<P>& vs) {
  double s = 0.0;
  dsp::detail::Hood h;
  for (const P& v : vs) {
    layer.gather_at<3>(v.x, v.y, v.z, h);
    s += hood_sum(h);
  }
  return s;
}

/// The same Hood from an OpenVDB tree of the codes: vdb_gather's reads, then gather_at's costs.
template <bool kLeaves, class TreeT>
double vdb_hood(const TreeT& tree, const std::vector<double>& cost, const std::vector<P>& vs) {
  openvdb::tree::ValueAccessor<const TreeT> acc(tree);
  double s = 0.0;
  dsp::detail::Hood h;
  std::uint16_t ck[27];
  for (const P& v : vs) {
    vdb_gather<kLeaves>(acc, v, ck);
    std::uint32_t blocked = 0;
#pragma GCC unroll 27
    for (int k = 0; k < 27; ++k) {
      h.c[k] = cost[ck[k]];
      blocked |= static_cast<std::uint32_t>(ck[k] == 0) << k;
    }
    h.blocked = blocked;
    s += hood_sum(h);
  }
  return s;
}

/// The same Hood from the BlockArray copy of the codes: dsp_gather's reads (no window tests),
/// then gather_at's costs; what the storage costs without the layer's window handling.
double dsp_hood(const BlockArray<std::uint16_t>& a, const std::vector<double>& cost,
                const std::vector<P>& vs) {
  const std::uint32_t* table = a.table();
  const std::uint16_t* pool = a.pool();
  const auto nbx = static_cast<std::size_t>(a.blocks_x());
  const std::size_t nbxy = nbx * static_cast<std::size_t>(a.blocks_y());
  double s = 0.0;
  dsp::detail::Hood h;
  std::uint16_t ck[27];
  for (const P& v : vs) {
    if (static_cast<std::uint32_t>((v.x & 7) - 1) < 6u &&
        static_cast<std::uint32_t>((v.y & 7) - 1) < 6u &&
        static_cast<std::uint32_t>((v.z & 7) - 1) < 6u) {
      const std::uint16_t* c = a.block_data(a.block_of(v.x, v.y, v.z)) + a.offset_of(v.x, v.y, v.z);
#pragma GCC unroll 27
      for (int k = 0; k < 27; ++k)
        ck[k] = c[(k % 3 - 1) + 8 * (k / 3 % 3 - 1) + 64 * (k / 9 - 1)];
    } else {
      std::size_t tx[3], ty[3], tz[3];
      std::uint32_t lx[3], ly[3], lz[3];
      for (int d = 0; d < 3; ++d) {
        const std::int32_t ax = v.x + d - 1, ay = v.y + d - 1, az = v.z + d - 1;
        tx[d] = static_cast<std::size_t>(ax >> 3);
        ty[d] = nbx * static_cast<std::size_t>(ay >> 3);
        tz[d] = nbxy * static_cast<std::size_t>(az >> 3);
        lx[d] = static_cast<std::uint32_t>(ax & 7);
        ly[d] = static_cast<std::uint32_t>(ay & 7) << 3;
        lz[d] = static_cast<std::uint32_t>(az & 7) << 6;
      }
#pragma GCC unroll 27
      for (int k = 0; k < 27; ++k) {
        const int i = k % 3, j = k / 3 % 3, l = k / 9;
        ck[k] = pool[std::size_t{table[tx[i] + ty[j] + tz[l]]} * 512 + (lx[i] | ly[j] | lz[l])];
      }
    }
    std::uint32_t blocked = 0;
#pragma GCC unroll 27
    for (int k = 0; k < 27; ++k) {
      h.c[k] = cost[ck[k]];
      blocked |= static_cast<std::uint32_t>(ck[k] == 0) << k;
    }
    h.blocked = blocked;
    s += hood_sum(h);
  }
  return s;
}

// ---- measuring ----

struct Variant {
  std::string name;
  std::function<double(const std::vector<P>&)> run;  // the checksum
};

/// Runs every variant over `seq` and `rnd`, `rounds` times, alternating; prints a table row per
/// variant (median ns per neighbourhood, flood order and random order). False when two variants
/// disagree on a checksum.
bool measure(const std::string& what, const std::vector<Variant>& vs, const std::vector<P>& seq,
             const std::vector<P>& rnd, int rounds) {
  const std::size_t n = vs.size();
  std::vector<std::vector<double>> t_seq(n), t_rnd(n);
  std::vector<double> sum_seq(n), sum_rnd(n);
  for (int r = 0; r < rounds; ++r) {
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t i = (j + static_cast<std::size_t>(r)) % n;
      auto t0 = Clock::now();
      sum_seq[i] = vs[i].run(seq);
      t_seq[i].push_back(seconds_since(t0) * 1e9 / static_cast<double>(seq.size()));
      t0 = Clock::now();
      sum_rnd[i] = vs[i].run(rnd);
      t_rnd[i].push_back(seconds_since(t0) * 1e9 / static_cast<double>(rnd.size()));
    }
  }
  bool ok = true;
  std::printf("\n%s: ns per 3x3x3 neighbourhood, median of %d (min-max)\n", what.c_str(), rounds);
  std::printf("| variant | flood order | random order | checksum |\n|---|---|---|---|\n");
  for (std::size_t i = 0; i < n; ++i) {
    const bool agree = sum_seq[i] == sum_seq[0] && sum_rnd[i] == sum_rnd[0];
    ok = ok && agree;
    const auto [smin, smax] = std::minmax_element(t_seq[i].begin(), t_seq[i].end());
    const auto [rmin, rmax] = std::minmax_element(t_rnd[i].begin(), t_rnd[i].end());
    std::printf("| %s | %.1f (%.1f-%.1f) | %.1f (%.1f-%.1f) | %.17g%s |\n", vs[i].name.c_str(),
                median(t_seq[i]), *smin, *smax, median(t_rnd[i]), *rmin, *rmax, sum_seq[i],
                agree ? "" : " MISMATCH");
  }
  return ok;
}

/// The share of the vertices whose 3 x 3 x 3 neighbourhood lies in one 8^3 block.
double share_in_one_block(const std::vector<P>& vs) {
  std::size_t in_block = 0;
  for (const P& v : vs) {
    in_block += static_cast<std::uint32_t>((v.x & 7) - 1) < 6u &&
                static_cast<std::uint32_t>((v.y & 7) - 1) < 6u &&
                static_cast<std::uint32_t>((v.z & 7) - 1) < 6u;
  }
  return static_cast<double>(in_block) / static_cast<double>(vs.size());
}

/// The neighbourhood reads of one store (occupancy or cost codes): dsp's blocks, then the two
/// OpenVDB trees; `every_accessor` adds Tree::getValue and the registered accessor per vertex.
template <class T, class Tree543, class Tree433>
std::vector<Variant> read_variants(const BlockArray<T>& blocks, const Tree543& t543,
                                   const Tree433& t433, bool every_accessor) {
  std::vector<Variant> vs{
      {"dsp BlockArray::get x27", [&](const auto& v) { return double(dsp_get(blocks, v)); }},
      {"dsp gather (block fast path)",
       [&](const auto& v) { return double(dsp_gather(blocks, v)); }}};
  if (every_accessor) {
    vs.push_back({"OpenVDB 5,4,3 Tree::getValue x27",
                  [&](const auto& v) { return double(vdb_tree(t543, v)); }});
    vs.push_back({"OpenVDB 5,4,3 accessor per vertex (registered)",
                  [&](const auto& v) { return double(vdb_fresh<Tree543, true>(t543, v)); }});
  }
  const std::vector<Variant> rest{
      {"OpenVDB 5,4,3 accessor per vertex (unregistered)",
       [&](const auto& v) { return double(vdb_fresh<Tree543, false>(t543, v)); }},
      {"OpenVDB 5,4,3 accessor kept", [&](const auto& v) { return double(vdb_acc(t543, v)); }},
      {"OpenVDB 5,4,3 leaf-cache accessor kept",
       [&](const auto& v) { return double(vdb_acc1(t543, v)); }},
      {"OpenVDB 5,4,3 leaf fast path, getValue at borders",
       [&](const auto& v) { return double(vdb_leaf<false>(t543, v)); }},
      {"OpenVDB 5,4,3 leaf fast path, leaves at borders",
       [&](const auto& v) { return double(vdb_leaf<true>(t543, v)); }},
      {"OpenVDB 4,3,3 accessor kept", [&](const auto& v) { return double(vdb_acc(t433, v)); }},
      {"OpenVDB 4,3,3 leaf fast path, getValue at borders",
       [&](const auto& v) { return double(vdb_leaf<false>(t433, v)); }},
      {"OpenVDB 4,3,3 leaf fast path, leaves at borders",
       [&](const auto& v) { return double(vdb_leaf<true>(t433, v)); }}};
  vs.insert(vs.end(), rest.begin(), rest.end());
  return vs;
}

/// Whether every cell of the box [x0, x1) x [y0, y1) x [z0, z1) reads the same in a and tree.
template <class T, class TreeT>
bool same_cells(const BlockArray<T>& a, const TreeT& tree, std::int32_t x0, std::int32_t y0,
                std::int32_t z0, std::int32_t x1, std::int32_t y1, std::int32_t z1) {
  openvdb::tree::ValueAccessor<const TreeT> acc(tree);
  for (std::int32_t x = x0; x < x1; ++x) {
    for (std::int32_t y = y0; y < y1; ++y) {
      for (std::int32_t z = z0; z < z1; ++z) {
        if (acc.getValue(openvdb::Coord(x, y, z)) != a.get(x, y, z))
          return false;
      }
    }
  }
  return true;
}

template <class TreeT>
std::string tree_shape(const TreeT& tree) {
  std::vector<openvdb::Index32> counts = tree.nodeCount();  // leaves first
  std::string s;
  for (std::size_t i = counts.size(); i-- > 0;)
    s += (s.empty() ? "" : "/") + std::to_string(counts[i]);
  return s;
}

bool run_map(const std::string& path, std::size_t n_vertices, int rounds) {
  std::printf("\n## %s\n", path.c_str());
  std::printf("load average at start: %s\n", load_average().c_str());
  auto read = dsp::io::read_octomap(path);
  if (!read) {
    std::fprintf(stderr, "%s\n", read.error().c_str());
    return false;
  }
  const dsp::OccupancyGrid grid = std::move(read.value());
  const dsp::GridGeometry& g = grid.geometry();
  std::printf(
      "grid %d x %d x %d = %zu cells at %.3f m; %zu free, %zu occupied; %zu of %zu blocks "
      "own storage\n",
      g.size_x, g.size_y, g.size_z, g.cell_count(), g.resolution_m, grid.count(CellState::free),
      grid.count(CellState::occupied), grid.blocks().own_blocks(), grid.blocks().block_count());
  bool ok = true;

  // ---- occupancy: build from the octree's leaves ----
  const std::vector<Leaf> leaves = octree_leaves(path, g);
  std::size_t unit = 0;
  for (const Leaf& l : leaves)
    unit += l.side == 1;
  std::printf("octree: %zu leaves (%zu of one voxel)\n", leaves.size(), unit);
  const auto unknown = static_cast<std::uint8_t>(CellState::unknown);
  std::vector<double> t_read, t_dsp, t_543, t_433;
  dsp::OccupancyGrid from_leaves;
  VdbTree<std::uint8_t, 5, 4> occ543(unknown);
  VdbTree<std::uint8_t, 4, 3> occ433(unknown);
  for (int r = 0; r < rounds; ++r) {
    // Alternating: the reader (file to grid, dsp's decoder), dsp's grid from the leaves, the trees.
    auto t0 = Clock::now();
    auto again = dsp::io::read_octomap(path);
    t_read.push_back(seconds_since(t0));
    t0 = Clock::now();
    from_leaves = dsp_from_leaves(g, leaves);
    t_dsp.push_back(seconds_since(t0));
    occ543.clear();
    t0 = Clock::now();
    vdb_from_leaves(occ543, leaves);
    t_543.push_back(seconds_since(t0));
    occ433.clear();
    t0 = Clock::now();
    vdb_from_leaves(occ433, leaves);
    t_433.push_back(seconds_since(t0));
  }
  // The grid's states as bytes (for the check).
  const BlockArray<std::uint8_t> occ = dsp_from_blocks(grid.blocks(), unknown);
  if (!(from_leaves == grid)) {
    std::printf("MISMATCH: dsp's grid from the leaves differs from read_octomap's\n");
    ok = false;
  }
  if (!same_cells(occ, occ543, 0, 0, 0, g.size_x, g.size_y, g.size_z) ||
      !same_cells(occ, occ433, 0, 0, 0, g.size_x, g.size_y, g.size_z)) {
    std::printf("MISMATCH: an OpenVDB tree differs from dsp's grid\n");
    ok = false;
  }
  std::printf("\noccupancy (uint8), built from the octree's leaves: median of %d\n", rounds);
  std::printf("| storage | build ms | memory MB | nodes (root children/.../leaves) |\n");
  std::printf("|---|---|---|---|\n");
  std::printf("| dsp read_octomap (file to grid) | %.1f | %.2f | %zu own blocks |\n",
              1e3 * median(t_read), mb(grid.memory_bytes()), grid.blocks().own_blocks());
  std::printf("| dsp OccupancyGrid::fill per leaf | %.1f | %.2f | %zu own blocks |\n",
              1e3 * median(t_dsp), mb(from_leaves.memory_bytes()),
              from_leaves.blocks().own_blocks());
  std::printf("| OpenVDB 5,4,3 fill per leaf + prune | %.1f | %.2f | %s |\n", 1e3 * median(t_543),
              mb(occ543.memUsage()), tree_shape(occ543).c_str());
  std::printf("| OpenVDB 4,3,3 fill per leaf + prune | %.1f | %.2f | %s |\n", 1e3 * median(t_433),
              mb(occ433.memUsage()), tree_shape(occ433).c_str());

  // ---- occupancy: the same trees from dsp's blocks ----
  {
    std::vector<double> c_dsp, c_543, c_433;
    BlockArray<std::uint8_t> copy;
    VdbTree<std::uint8_t, 5, 4> b543(unknown);
    VdbTree<std::uint8_t, 4, 3> b433(unknown);
    for (int r = 0; r < rounds; ++r) {
      auto t0 = Clock::now();
      copy = dsp_from_blocks(grid.blocks(), unknown);
      c_dsp.push_back(seconds_since(t0));
      b543.clear();
      t0 = Clock::now();
      vdb_from_blocks(b543, grid.blocks());
      c_543.push_back(seconds_since(t0));
      b433.clear();
      t0 = Clock::now();
      vdb_from_blocks(b433, grid.blocks());
      c_433.push_back(seconds_since(t0));
    }
    std::printf("\noccupancy (uint8), copied block by block from dsp's grid: median of %d\n",
                rounds);
    std::printf("| storage | build ms | memory MB | nodes |\n|---|---|---|---|\n");
    std::printf("| dsp BlockArray (fill_blocks, paste_brick) | %.1f | %.2f | %zu own blocks |\n",
                1e3 * median(c_dsp), mb(copy.memory_bytes()), copy.own_blocks());
    std::printf("| OpenVDB 5,4,3 (addTile, touchLeaf + buffer) | %.1f | %.2f | %s |\n",
                1e3 * median(c_543), mb(b543.memUsage()), tree_shape(b543).c_str());
    std::printf("| OpenVDB 4,3,3 (addTile, touchLeaf + buffer) | %.1f | %.2f | %s |\n",
                1e3 * median(c_433), mb(b433.memUsage()), tree_shape(b433).c_str());
  }

  // ---- the vertices ----
  const auto t_flood = Clock::now();
  const std::vector<P> seq = flood(grid, n_vertices);
  std::vector<P> rnd = seq;
  std::shuffle(rnd.begin(), rnd.end(), std::mt19937_64(19));
  std::printf("\nvertices: %zu (flood %.2f s)\n", seq.size(), seconds_since(t_flood));
  if (seq.empty())
    return ok;
  std::printf("occupancy: %.1f%% of the neighbourhoods in one block\n",
              100.0 * share_in_one_block(seq));
  ok = measure("occupancy (uint8)", read_variants(grid.blocks(), occ543, occ433, true), seq, rnd,
               rounds) &&
       ok;

  // ---- cost codes ----
  const dsp::CostParams params{};
  dsp::detail::CostLayer layer;
  auto t0 = Clock::now();
  (void)layer.build(grid, params);
  const double t_layer = seconds_since(t0);
  const std::uint16_t rock = layer.code_for(CellState::unknown, dsp::kNoObstacle);
  // The layer's codes, block by block of its box (padding as rock), and a cost per code.
  BlockArray<std::uint16_t> codes;
  std::vector<double> cost(65536, 0.0);
  {
    t0 = Clock::now();
    std::vector<std::uint8_t> seen(65536, 0);
    codes.reset(layer.px(), layer.py(), layer.pz(), rock);
    std::vector<std::uint16_t> brick(512);
    for (std::int32_t kz = 0; kz < codes.blocks_z(); ++kz) {
      for (std::int32_t ky = 0; ky < codes.blocks_y(); ++ky) {
        for (std::int32_t kx = 0; kx < codes.blocks_x(); ++kx) {
          bool uniform = true;
          for (std::int32_t i = 0; i < 512; ++i) {
            const std::int32_t x = 8 * kx + (i & 7), y = 8 * ky + (i >> 3 & 7),
                               z = 8 * kz + (i >> 6);
            const bool window = x >= layer.ox() && y >= layer.oy() && z >= layer.oz() &&
                                x < layer.ox() + g.size_x && y < layer.oy() + g.size_y &&
                                z < layer.oz() + g.size_z;
            const std::uint16_t c = window ? layer.code_at(x, y, z) : rock;
            brick[static_cast<std::size_t>(i)] = c;
            uniform = uniform && c == brick[0];
            if (window && seen[c] == 0) {
              seen[c] = 1;
              cost[c] = layer.cost_at(
                  layer.vertex(dsp::Cell{x - layer.ox(), y - layer.oy(), z - layer.oz()}));
            }
          }
          if (uniform) {
            if (brick[0] != rock)
              codes.fill_blocks(kx, ky, kz, kx, ky, kz, brick[0]);
          } else {
            codes.paste_brick(8 * kx, 8 * ky, 8 * kz, brick.data());
          }
        }
      }
    }
    std::printf(
        "\ncost layer: built in %.2f s (CostLayer::build, %.2f MB); its codes copied in "
        "%.2f s (untimed below)\n",
        t_layer, mb(layer.memory_bytes()), seconds_since(t0));
  }
  std::vector<double> c_dsp, c_543, c_433;
  BlockArray<std::uint16_t> copy;
  VdbTree<std::uint16_t, 5, 4> code543(rock);
  VdbTree<std::uint16_t, 4, 3> code433(rock);
  for (int r = 0; r < rounds; ++r) {
    t0 = Clock::now();
    copy = dsp_from_blocks(codes, rock);
    c_dsp.push_back(seconds_since(t0));
    code543.clear();
    t0 = Clock::now();
    vdb_from_blocks(code543, codes);
    c_543.push_back(seconds_since(t0));
    code433.clear();
    t0 = Clock::now();
    vdb_from_blocks(code433, codes);
    c_433.push_back(seconds_since(t0));
  }
  if (!same_cells(codes, code543, 0, 0, 0, layer.px(), layer.py(), layer.pz())) {
    std::printf("MISMATCH: the OpenVDB tree of codes differs from the copy of the layer\n");
    ok = false;
  }
  std::printf("\ncost codes (uint16), copied block by block from the layer: median of %d\n",
              rounds);
  std::printf("| storage | build ms | memory MB | nodes |\n|---|---|---|---|\n");
  std::printf("| dsp BlockArray (fill_blocks, paste_brick) | %.1f | %.2f | %zu own blocks |\n",
              1e3 * median(c_dsp), mb(copy.memory_bytes()), copy.own_blocks());
  std::printf("| OpenVDB 5,4,3 (addTile, touchLeaf + buffer) | %.1f | %.2f | %s |\n",
              1e3 * median(c_543), mb(code543.memUsage()), tree_shape(code543).c_str());
  std::printf("| OpenVDB 4,3,3 (addTile, touchLeaf + buffer) | %.1f | %.2f | %s |\n",
              1e3 * median(c_433), mb(code433.memUsage()), tree_shape(code433).c_str());

  // The vertices in the layer's padded coordinates.
  std::vector<P> pseq = seq, prnd = rnd;
  for (auto* vs : {&pseq, &prnd}) {
    for (P& v : *vs)
      v = P{v.x + layer.ox(), v.y + layer.oy(), v.z + layer.oz()};
  }
  std::printf("codes: %.1f%% of the neighbourhoods in one block\n",
              100.0 * share_in_one_block(pseq));
  ok = measure("cost codes (uint16)", read_variants(codes, code543, code433, false), pseq, prnd,
               rounds) &&
       ok;
  ok =
      measure("the search's Hood (27 costs and the blocked mask)",
              {{"dsp CostLayer::gather_at<3>", [&](const auto& v) { return layer_hood(layer, v); }},
               {"dsp gather (no window tests) + costs",
                [&](const auto& v) { return dsp_hood(codes, cost, v); }},
               {"OpenVDB 5,4,3 leaf fast path, getValue at borders + costs",
                [&](const auto& v) { return vdb_hood<false>(code543, cost, v); }},
               {"OpenVDB 5,4,3 leaf fast path, leaves at borders + costs",
                [&](const auto& v) { return vdb_hood<true>(code543, cost, v); }},
               {"OpenVDB 4,3,3 leaf fast path, getValue at borders + costs",
                [&](const auto& v) { return vdb_hood<false>(code433, cost, v); }},
               {"OpenVDB 4,3,3 leaf fast path, leaves at borders + costs",
                [&](const auto& v) { return vdb_hood<true>(code433, cost, v); }}},
              pseq, prnd, rounds) &&
      ok;
  std::printf("\nload average at end: %s\n", load_average().c_str());
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dsp's block storage against OpenVDB trees on OctoMaps"};
  std::size_t vertices = 3000000;
  int rounds = 5;
  std::vector<std::string> maps;
  app.add_option("--vertices", vertices, "flood vertices per map (default 3000000)");
  app.add_option("--rounds", rounds, "rounds per measure; medians reported (default 5)");
  app.add_option("maps", maps, "OctoMap .bt files")->required();
  CLI11_PARSE(app, argc, argv);
  openvdb::initialize();
  std::printf("OpenVDB %s, dsp blocks of %d^3\n", openvdb::getLibraryVersionString(),
              dsp::block_side(false));
  bool ok = true;
  for (const std::string& m : maps)
    ok = run_map(m, vertices, rounds) && ok;
  std::printf("\n%s\n", ok ? "all checks passed" : "CHECK FAILED");
  return ok ? 0 : 1;
}
