// dsp_mine_gen: a synthetic mine written as an OctoMap `.bt` file, with queries and map updates
// for it: the measuring instrument of mine-scale maps (scripts/mine_bench.py runs it).
//
//   dsp_mine_gen --resolution 0.2 --out build/mines/mine_0.2
//   -> mine_0.2.bt, .queries (`dsp plan --queries`), .robot.queries (the first query alone),
//      .updates (`dsp plan --updates`), .json (parameters, counts, queries in cells and metres)
//
//   dsp_mine_gen --layout irregular --resolution 0.2 --out build/mines/irregular_0.2
//
// Two layouts (bench/mine_layout.hpp): `lattice` (the default: two levels of
// straight drifts over a jittered grid of junctions, shafts; bench/mine_layout_lattice.cpp) and
// `irregular` (three levels of winding drifts off a spiral decline, ramps, branches,
// cross-cuts, dead ends, plugs of unknown cells across drifts on the routes;
// bench/mine_layout_irregular.cpp). Both have unseen patches of wall (holes of unknown cells in
// the shell) and a frontier: past x = frontier_x_m the lowest level is not mapped, its drifts end
// open into unknown space. This file turns a layout into cells, a tree, queries and updates, the
// same for both. Free cells are the drifts', ramps' and shafts' interiors; occupied cells the
// one-cell shell around them (every non-free 26-neighbour of a free cell, holes, plugs and the
// frontier excepted); everything else is unknown, i.e. not in the tree. Seeded and
// deterministic: the same parameters give the same files.
//
// Cells: cell (i, j, k) of the box is the voxel of centre ((i + 0.5) r, (j + 0.5) r, (k + 0.5) r)
// metres, OctoMap key 32768 + i (etc.), so metres are the tree's own coordinates. The generator
// keeps the mapped cells inside the box and lets them reach all six of its sides, so the grid dsp
// reads (the leaves' bounding box) is the box: query and update cells are box cells; the JSON
// says so ("grid_offset_cells", subtracted if it ever is not zero).
//
// Speed: the box is cut into 16^3-cell blocks (OctoMap octants of depth 12); only blocks near a
// drift or shaft are visited, each is classified cell by cell, and its octants that are all free
// or all occupied become single leaves of the tree, built directly with liboctomap's node API
// (the path from the root created with createNodeChild, no per-cell updateNode): a 0.1 m mine
// (7.5 G cells in the box, ~100 M mapped) is written in seconds. liboctomap only serves the
// benchmarks and tests, never the library.
#include "mine_layout.hpp"

#include <octomap/OcTree.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

using namespace dsp_mine;

enum class State : std::uint8_t { unknown = 0, free = 1, occupied = 2, mixed = 3 };

constexpr int kBlock = 16;  // cells per block side: an octant of depth 16 - 4 = 12
constexpr int kBlockDepth = 12;
constexpr int kHalo = kBlock + 2;
constexpr unsigned kKeyOffset = 32768;  // OctoMap key of cell 0 (coordinate 0 m)

/// A layout's geometry in cells, and the one rule that says what state each cell has.
class Mine {
 public:
  Mine(MineParams p, MineLayout layout) : p_(std::move(p)), layout_(std::move(layout)) {
    for (int a = 0; a < 3; ++a)
      n_[a] = static_cast<int>(std::lround(p_.box_m[a] / p_.resolution_m));
    all_prims_.resize(layout_.prims.size());
    std::iota(all_prims_.begin(), all_prims_.end(), 0u);
    all_holes_.resize(layout_.holes.size());
    std::iota(all_holes_.begin(), all_holes_.end(), 0u);
    all_plugs_.resize(layout_.plugs.size());
    std::iota(all_plugs_.begin(), all_plugs_.end(), 0u);
  }

  [[nodiscard]] const MineParams& params() const { return p_; }
  [[nodiscard]] const MineLayout& layout() const { return layout_; }
  [[nodiscard]] const std::array<int, 3>& cells() const { return n_; }
  [[nodiscard]] const std::vector<Prim>& prims() const { return layout_.prims; }
  [[nodiscard]] const std::vector<Box3>& holes() const { return layout_.holes; }
  [[nodiscard]] const std::vector<Plug>& plugs() const { return layout_.plugs; }
  [[nodiscard]] double frontier_x() const { return layout_.frontier_x; }

  [[nodiscard]] Vec3 centre(int i, int j, int k) const {
    const double r = p_.resolution_m;
    return {(i + 0.5) * r, (j + 0.5) * r, (k + 0.5) * r};
  }
  [[nodiscard]] std::array<int, 3> cell_of(const Vec3& m) const {
    const double r = p_.resolution_m;
    return {static_cast<int>(std::floor(m.x / r)), static_cast<int>(std::floor(m.y / r)),
            static_cast<int>(std::floor(m.z / r))};
  }
  [[nodiscard]] bool in_box(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < n_[0] && j < n_[1] && k < n_[2];
  }
  /// The unmapped part of the lower level past the frontier.
  [[nodiscard]] bool in_cut(const Vec3& c) const {
    return c.x >= layout_.frontier_x && c.z < layout_.cut_top_z;
  }

  /// Free: inside a drift, ramp or shaft (of `candidates`), one cell or more inside the box (so
  /// that the shell fits), not past the frontier, not in a plug (of `plugs`).
  [[nodiscard]] bool free_cell(int i, int j, int k, const std::vector<std::uint32_t>& candidates,
                               const std::vector<std::uint32_t>& plugs) const {
    if (i < 1 || j < 1 || k < 1 || i > n_[0] - 2 || j > n_[1] - 2 || k > n_[2] - 2)
      return false;
    const Vec3 c = centre(i, j, k);
    if (in_cut(c))
      return false;
    for (const std::uint32_t q : candidates)
      if (layout_.prims[q].contains(c)) {
        for (const std::uint32_t g : plugs)
          if (layout_.plugs[g].contains(c))
            return false;
        return true;
      }
    return false;
  }
  /// Not free, yet never occupied: outside the box, past the frontier, in an unseen patch or plug.
  [[nodiscard]] bool forced_unknown(int i, int j, int k,
                                    const std::vector<std::uint32_t>& hole_candidates,
                                    const std::vector<std::uint32_t>& plugs) const {
    if (!in_box(i, j, k))
      return true;
    const Vec3 c = centre(i, j, k);
    if (in_cut(c))
      return true;
    for (const std::uint32_t h : hole_candidates)
      if (layout_.holes[h].contains(c))
        return true;
    for (const std::uint32_t g : plugs)
      if (layout_.plugs[g].contains(c))
        return true;
    return false;
  }

  /// The state of one cell from every primitive, hole and plug (slow: for queries and updates).
  [[nodiscard]] State cell_state(int i, int j, int k) const {
    if (free_cell(i, j, k, all_prims_, all_plugs_))
      return State::free;
    if (forced_unknown(i, j, k, all_holes_, all_plugs_))
      return State::unknown;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (free_cell(i + dx, j + dy, k + dz, all_prims_, all_plugs_))
            return State::occupied;
    return State::unknown;
  }
  /// The state a cell would have if no patch of wall were unseen (plugs stay unseen).
  [[nodiscard]] State cell_state_seen(int i, int j, int k) const {
    const State s = cell_state(i, j, k);
    if (s != State::unknown || !in_box(i, j, k) || in_cut(centre(i, j, k)))
      return s;
    for (const std::uint32_t g : all_plugs_)
      if (layout_.plugs[g].contains(centre(i, j, k)))
        return s;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (free_cell(i + dx, j + dy, k + dz, all_prims_, all_plugs_))
            return State::occupied;
    return State::unknown;
  }

  [[nodiscard]] const Prim& robot_drift() const { return layout_.prims[layout_.robot_drift]; }
  [[nodiscard]] const Box3& robot_hole() const { return layout_.holes[layout_.robot_hole]; }

 private:
  MineParams p_;
  MineLayout layout_;
  std::array<int, 3> n_{};
  std::vector<std::uint32_t> all_prims_, all_holes_, all_plugs_;
};

/// liboctomap's OcTree with access to its root, so that the tree can be built top-down: a
/// uniform octant becomes one leaf at its own depth (liboctomap 1.9 has no public call that sets
/// a node at a depth above 16).
class MineTree : public octomap::OcTree {
 public:
  explicit MineTree(double resolution_m) : octomap::OcTree(resolution_m) {}
  octomap::OcTreeNode* ensure_root() {
    if (root == nullptr) {
      root = new octomap::OcTreeNode();
      tree_size = 1;
    }
    return root;
  }
};

struct Counts {
  std::uint64_t free = 0, occupied = 0;
  std::array<int, 3> lo{INT32_MAX, INT32_MAX, INT32_MAX};
  std::array<int, 3> hi{-1, -1, -1};
};

/// One block's cells (x fastest), the octants of which become nodes.
class BlockWriter {
 public:
  BlockWriter(MineTree& tree, const std::array<State, kBlock * kBlock * kBlock>& cells)
      : tree_(tree), cells_(cells) {}

  /// The uniform state of the cube of side `size` at (x0, y0, z0), or State::mixed.
  [[nodiscard]] State uniform(int x0, int y0, int z0, int size) const {
    const State first = cells_[index(x0, y0, z0)];
    for (int z = z0; z < z0 + size; ++z)
      for (int y = y0; y < y0 + size; ++y)
        for (int x = x0; x < x0 + size; ++x)
          if (cells_[index(x, y, z)] != first)
            return State::mixed;
    return first;
  }

  /// Fills `node` (the octant of side `size` at (x0, y0, z0), state `s`, not unknown).
  void fill(octomap::OcTreeNode* node, int x0, int y0, int z0, int size, State s) {
    if (s != State::mixed) {
      node->setLogOdds(s == State::free ? tree_.getClampingThresMinLog()
                                        : tree_.getClampingThresMaxLog());
      return;
    }
    const int half = size / 2;
    for (unsigned c = 0; c < 8; ++c) {
      const int x = x0 + ((c & 1u) ? half : 0);
      const int y = y0 + ((c & 2u) ? half : 0);
      const int z = z0 + ((c & 4u) ? half : 0);
      const State cs = uniform(x, y, z, half);
      if (cs == State::unknown)
        continue;
      fill(tree_.createNodeChild(node, c), x, y, z, half, cs);
    }
    node->updateOccupancyChildren();  // an inner node holds its children's maximum
  }

 private:
  static std::size_t index(int x, int y, int z) {
    return static_cast<std::size_t>(x + kBlock * (y + kBlock * z));
  }
  MineTree& tree_;
  const std::array<State, kBlock * kBlock * kBlock>& cells_;
};

struct BlockWork {
  std::vector<std::uint32_t> prims, holes, plugs;
};

std::uint64_t block_key(int bx, int by, int bz) {
  return static_cast<std::uint64_t>(bx) | (static_cast<std::uint64_t>(by) << 21) |
         (static_cast<std::uint64_t>(bz) << 42);
}

/// Every block of cells near a drift, ramp or shaft, and the primitives, patches and plugs it
/// must test.
std::vector<std::pair<std::uint64_t, BlockWork>> blocks_of(const Mine& mine) {
  const double r = mine.params().resolution_m;
  const double bs = kBlock * r;
  const auto& n = mine.cells();
  const std::array<int, 3> nb{(n[0] + kBlock - 1) / kBlock, (n[1] + kBlock - 1) / kBlock,
                              (n[2] + kBlock - 1) / kBlock};
  std::unordered_map<std::uint64_t, BlockWork> map;
  const auto range = [&](const Vec3& lo, const Vec3& hi, std::array<int, 3>& b0,
                         std::array<int, 3>& b1) {
    const std::array<double, 3> l{lo.x, lo.y, lo.z}, h{hi.x, hi.y, hi.z};
    for (int a = 0; a < 3; ++a) {
      // one cell of margin: the shell, and the halo of the neighbouring block
      b0[a] = std::max(0, static_cast<int>(std::floor((l[a] - 2 * r) / bs)));
      b1[a] = std::min(nb[a] - 1, static_cast<int>(std::floor((h[a] + 2 * r) / bs)));
    }
  };
  const double reach = 2.0 * r + 0.5 * std::sqrt(2.0) * bs;  // block centre to its halo's corner
  for (std::uint32_t q = 0; q < mine.prims().size(); ++q) {
    const Prim& p = mine.prims()[q];
    const auto bounds = p.bounds();
    std::array<int, 3> b0{}, b1{};
    range(bounds[0], bounds[1], b0, b1);
    for (int bz = b0[2]; bz <= b1[2]; ++bz)
      for (int by = b0[1]; by <= b1[1]; ++by)
        for (int bx = b0[0]; bx <= b1[0]; ++bx) {
          if (p.kind != Prim::Kind::shaft &&
              p.xy_distance((bx + 0.5) * bs, (by + 0.5) * bs) > p.half_width + reach)
            continue;
          map[block_key(bx, by, bz)].prims.push_back(q);
        }
  }
  // Holes and plugs only change cells near a drift: they join the blocks already listed.
  const auto attach = [&](const Box3& b, std::uint32_t id, auto member) {
    std::array<int, 3> b0{}, b1{};
    range(b.lo, b.hi, b0, b1);
    for (int bz = b0[2]; bz <= b1[2]; ++bz)
      for (int by = b0[1]; by <= b1[1]; ++by)
        for (int bx = b0[0]; bx <= b1[0]; ++bx) {
          auto it = map.find(block_key(bx, by, bz));
          if (it != map.end())
            (it->second.*member).push_back(id);
        }
  };
  for (std::uint32_t h = 0; h < mine.holes().size(); ++h)
    attach(mine.holes()[h], h, &BlockWork::holes);
  for (std::uint32_t g = 0; g < mine.plugs().size(); ++g)
    attach(mine.plugs()[g].bounds(), g, &BlockWork::plugs);
  std::vector<std::pair<std::uint64_t, BlockWork>> out(map.begin(), map.end());
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

/// Classifies every block's cells and hangs its octants into the tree.
Counts build_tree(const Mine& mine, MineTree& tree) {
  Counts counts;
  octomap::OcTreeNode* root = tree.ensure_root();
  std::array<std::uint8_t, kHalo * kHalo * kHalo> is_free{};
  std::array<std::uint8_t, kHalo * kHalo * kHalo> near{};  // a free cell among the 26 neighbours
  std::array<std::uint8_t, kHalo * kHalo * kHalo> tmp{};
  std::array<State, kBlock * kBlock * kBlock> cells{};
  const auto hidx = [](int x, int y, int z) {
    return static_cast<std::size_t>(x + kHalo * (y + kHalo * z));
  };
  for (const auto& [key, work] : blocks_of(mine)) {
    const int bx = static_cast<int>(key & 0x1FFFFF), by = static_cast<int>((key >> 21) & 0x1FFFFF),
              bz = static_cast<int>(key >> 42);
    const int x0 = bx * kBlock - 1, y0 = by * kBlock - 1, z0 = bz * kBlock - 1;  // halo corner
    bool any_free = false;
    for (int z = 0; z < kHalo; ++z)
      for (int y = 0; y < kHalo; ++y)
        for (int x = 0; x < kHalo; ++x) {
          const bool f = mine.free_cell(x0 + x, y0 + y, z0 + z, work.prims, work.plugs);
          is_free[hidx(x, y, z)] = f;
          any_free |= f;
        }
    if (!any_free)
      continue;
    // near = is_free dilated by one cell in x, then y, then z (the 26-neighbourhood).
    for (int z = 0; z < kHalo; ++z)
      for (int y = 0; y < kHalo; ++y)
        for (int x = 0; x < kHalo; ++x)
          near[hidx(x, y, z)] = is_free[hidx(x, y, z)] | (x > 0 ? is_free[hidx(x - 1, y, z)] : 0) |
                                (x + 1 < kHalo ? is_free[hidx(x + 1, y, z)] : 0);
    for (int z = 0; z < kHalo; ++z)
      for (int y = 0; y < kHalo; ++y)
        for (int x = 0; x < kHalo; ++x)
          tmp[hidx(x, y, z)] = near[hidx(x, y, z)] | (y > 0 ? near[hidx(x, y - 1, z)] : 0) |
                               (y + 1 < kHalo ? near[hidx(x, y + 1, z)] : 0);
    for (int z = 0; z < kHalo; ++z)
      for (int y = 0; y < kHalo; ++y)
        for (int x = 0; x < kHalo; ++x)
          near[hidx(x, y, z)] = tmp[hidx(x, y, z)] | (z > 0 ? tmp[hidx(x, y, z - 1)] : 0) |
                                (z + 1 < kHalo ? tmp[hidx(x, y, z + 1)] : 0);
    bool any = false;
    for (int z = 0; z < kBlock; ++z)
      for (int y = 0; y < kBlock; ++y)
        for (int x = 0; x < kBlock; ++x) {
          const std::size_t h = hidx(x + 1, y + 1, z + 1);
          const int i = x0 + 1 + x, j = y0 + 1 + y, k = z0 + 1 + z;
          State s = State::unknown;
          if (is_free[h])
            s = State::free;
          else if (near[h] && !mine.forced_unknown(i, j, k, work.holes, work.plugs))
            s = State::occupied;
          cells[static_cast<std::size_t>(x + kBlock * (y + kBlock * z))] = s;
          if (s == State::unknown)
            continue;
          any = true;
          (s == State::free ? counts.free : counts.occupied) += 1;
          const std::array<int, 3> c{i, j, k};
          for (int a = 0; a < 3; ++a) {
            counts.lo[a] = std::min(counts.lo[a], c[a]);
            counts.hi[a] = std::max(counts.hi[a], c[a]);
          }
        }
    if (!any)
      continue;
    // The path from the root to the block's octant (depth 12), then the block's own octants.
    const std::array<unsigned, 3> k{kKeyOffset + static_cast<unsigned>(bx * kBlock),
                                    kKeyOffset + static_cast<unsigned>(by * kBlock),
                                    kKeyOffset + static_cast<unsigned>(bz * kBlock)};
    octomap::OcTreeNode* node = root;
    for (int depth = 0; depth < kBlockDepth; ++depth) {
      const unsigned bit = 15u - static_cast<unsigned>(depth);
      const unsigned pos =
          ((k[0] >> bit) & 1u) | (((k[1] >> bit) & 1u) << 1) | (((k[2] >> bit) & 1u) << 2);
      node = tree.nodeChildExists(node, pos) ? tree.getNodeChild(node, pos)
                                             : tree.createNodeChild(node, pos);
    }
    BlockWriter writer(tree, cells);
    writer.fill(node, 0, 0, 0, kBlock, writer.uniform(0, 0, 0, kBlock));
  }
  tree.updateInnerOccupancy();
  return counts;
}

std::string format_cell(const std::array<int, 3>& c) {
  return std::to_string(c[0]) + " " + std::to_string(c[1]) + " " + std::to_string(c[2]);
}

const char* state_name(State s) {
  return s == State::free ? "free" : s == State::occupied ? "occupied" : "unknown";
}

struct Query {
  std::string name;
  Vec3 start_m, goal_m;
  std::array<int, 3> start{}, goal{};
  State goal_state = State::free;
};

struct Update {
  std::string what;
  std::vector<std::pair<std::array<int, 3>, State>> cells;
};

/// The cells of a box of metres.
template <class F>
void for_cells_in(const Mine& mine, const Box3& b, F&& f) {
  const auto lo = mine.cell_of(b.lo);
  const auto hi = mine.cell_of(b.hi);
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i)
        if (mine.in_box(i, j, k) && b.contains(mine.centre(i, j, k)))
          f(std::array<int, 3>{i, j, k});
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dsp_mine_gen: a synthetic mine as an OctoMap .bt file, with queries and updates"};
  MineParams p;
  std::string out = "mine";
  std::vector<double> box;
  app.add_option("--resolution", p.resolution_m, "cell size in metres (0.4)");
  app.add_option("--out", out,
                 "output prefix: PREFIX.bt, .queries, .robot.queries, .updates, .json");
  app.add_option("--seed", p.seed, "random seed (1)");
  app.add_option("--box", box, "box size in metres, X,Y,Z (500,500,30)")
      ->delimiter(',')
      ->expected(3);
  app.add_option("--levels", p.level_floors_m,
                 "floor height of each level, lowest first (2,16; irregular: 2,12,22)")
      ->delimiter(',');
  app.add_option("--drift-width", p.drift_width_m, "metres (4)");
  app.add_option("--drift-height", p.drift_height_m, "metres (4)");
  app.add_option("--spacing", p.junction_spacing_m, "junction grid spacing, metres (110)");
  app.add_option("--margin", p.margin_m,
                 "box side to outer junctions (irregular: to corner targets), metres (30)");
  app.add_option("--jitter", p.jitter_m, "junction jitter, metres (8)");
  app.add_option("--loops", p.loop_fraction, "share of non-tree edges kept (0.15)");
  app.add_option("--shafts", p.shafts,
                 "shafts between levels (3; irregular: raises to the surface, 1)");
  app.add_option("--shaft-width", p.shaft_width_m, "metres (4)");
  app.add_option("--sump", p.sump_m, "shaft depth below the lowest floor, metres (2)");
  app.add_option("--holes-per-km", p.holes_per_km, "unseen wall patches per km of drift (20)");
  app.add_option("--hole-size", p.hole_size_m, "side of a patch, metres (2)");
  app.add_option("--frontier-x", p.frontier_x_m,
                 "lowest level unmapped past this x, metres (lattice: 0.2 spacings before the "
                 "last column; irregular: 0.85 of the box's x)");
  app.add_option("--frontier-goal", p.frontier_goal_m,
                 "the goal in unknown: this far past the frontier along a drift, metres (10)");
  app.add_option("--layout", p.layout,
                 "lattice (a grid of straight drifts) or irregular (winding drifts on "
                 "three levels off a spiral decline; bench/mine_layout_irregular.cpp)")
      ->check(CLI::IsMember({"lattice", "irregular"}));
  // The irregular layout's own knobs (its defaults differ: --levels 2,12,22, --shafts 1).
  app.add_option("--grade", p.grade, "irregular: ramps' rise per metre (0.15)");
  app.add_option("--decline-radius", p.decline_radius_m,
                 "irregular: the spiral decline's radius, metres (15)");
  app.add_option("--branches", p.branches_per_level,
                 "irregular: random-walk branches per level (12)");
  app.add_option("--cross-cuts", p.cross_cuts_per_level,
                 "irregular: loop-closing cross-cuts "
                 "per level (5)");
  app.add_option("--plugs-per-km", p.plugs_per_km,
                 "irregular: plugs of unknown cells across random drifts, per km (1)");
  app.add_option("--plug-length", p.plug_length_m, "irregular: a plug's length, metres (1)");
  CLI11_PARSE(app, argc, argv);
  const bool irregular = p.layout == "irregular";
  if (irregular && app.count("--levels") == 0)
    p.level_floors_m = {2.0, 12.0, 22.0};
  if (irregular && app.count("--shafts") == 0)
    p.shafts = 1;
  if (!box.empty())
    p.box_m = {box[0], box[1], box[2]};
  if (!(p.resolution_m > 0) || p.level_floors_m.empty() ||
      p.level_floors_m.back() + p.drift_height_m >= p.box_m[2] ||
      p.level_floors_m.front() - p.sump_m < 0 ||
      (!irregular && p.margin_m - p.jitter_m < p.robot_from_side_m + 8.0)) {
    std::fprintf(stderr,
                 "dsp_mine_gen: the levels must fit in the box (sump included) and the west "
                 "drift must be at least %g m long (margin - jitter)\n",
                 p.robot_from_side_m + 8.0);
    return 2;
  }
  const auto t0 = Clock::now();
  MineLayout layout = irregular ? irregular_layout(p) : lattice_layout(p);
  const Mine mine(p, std::move(layout));
  const auto& n = mine.cells();
  if (n[0] > 32767 || n[1] > 32767 || n[2] > 32767) {
    std::fprintf(stderr, "dsp_mine_gen: %d x %d x %d cells: more than an OctoMap's keys hold\n",
                 n[0], n[1], n[2]);
    return 2;
  }
  MineTree tree(p.resolution_m);
  const Counts counts = build_tree(mine, tree);
  const double build_s = seconds_since(t0);
  const std::array<int, 3> offset = counts.lo;  // the grid dsp reads starts here
  const auto grid_cell = [&](const std::array<int, 3>& c) {
    return std::array<int, 3>{c[0] - offset[0], c[1] - offset[1], c[2] - offset[2]};
  };

  // Queries: the layout's, in metres; checked here, in cells.
  const Vec3 robot = robot_position(p, mine.layout());
  std::vector<Query> queries;
  for (const QuerySpec& q : mine.layout().queries)
    queries.push_back(
        {q.name, q.start_m, q.goal_m, {}, {}, q.goal_unknown ? State::unknown : State::free});
  for (Query& q : queries) {
    q.start = mine.cell_of(q.start_m);
    q.goal = mine.cell_of(q.goal_m);
    const State ss = mine.cell_state(q.start[0], q.start[1], q.start[2]);
    const State gs = mine.cell_state(q.goal[0], q.goal[1], q.goal[2]);
    if (ss != State::free || gs != q.goal_state) {
      std::fprintf(stderr, "dsp_mine_gen: query '%s': start %s, goal %s (expected free, %s)\n",
                   q.name.c_str(), state_name(ss), state_name(gs), state_name(q.goal_state));
      return 1;
    }
  }

  // Updates near the robot, on its only way out (the west drift, heading east): the sensor sees
  // the unseen patch of wall 2 m ahead; a boulder (a 1 m cube) on the path 3 m ahead; a rockfall
  // 8 m ahead closes all of the drift but 1 m along its south wall (2 cells thick); both are
  // cleared.
  std::vector<Update> updates;
  const double r = p.resolution_m;
  const double zf = p.level_floors_m.front();
  const auto free_cells_in = [&](const Box3& b, State to) {
    std::vector<std::pair<std::array<int, 3>, State>> cells;
    for_cells_in(mine, b, [&](const std::array<int, 3>& c) {
      if (mine.cell_state(c[0], c[1], c[2]) == State::free)
        cells.push_back({c, to});
    });
    return cells;
  };
  {
    Update u{"the unseen patch of wall 2 m ahead of the robot is seen (unknown to occupied)", {}};
    for_cells_in(mine, mine.robot_hole(), [&](const std::array<int, 3>& c) {
      if (mine.cell_state(c[0], c[1], c[2]) == State::unknown &&
          mine.cell_state_seen(c[0], c[1], c[2]) == State::occupied)
        u.cells.push_back({c, State::occupied});
    });
    updates.push_back(std::move(u));
  }
  const Box3 boulder{{robot.x + 2.5, robot.y - 0.5, robot.z - 0.5},
                     {robot.x + 3.5, robot.y + 0.5, robot.z + 0.5}};
  // (the gap on the south side, away from the robot's goal in the far north-east corner: through
  // a northern gap the path could keep its cost, and the repair would have little to do)
  const Box3 slab{
      {robot.x + 8.0, robot.y - 0.5 * p.drift_width_m + 1.0, zf - r},
      {robot.x + 8.0 + 2 * r, robot.y + 0.5 * p.drift_width_m + r, zf + p.drift_height_m + r}};
  updates.push_back({"a boulder (1 m cube) on the path 3 m ahead of the robot (free to occupied)",
                     free_cells_in(boulder, State::occupied)});
  updates.push_back(
      {"a rockfall 8 m ahead closes the drift but for 1 m along its south wall, 2 cells thick "
       "(free to occupied)",
       free_cells_in(slab, State::occupied)});
  {
    Update u{"the boulder and the rockfall are cleared (occupied to free)",
             free_cells_in(boulder, State::free)};
    for (const auto& c : free_cells_in(slab, State::free))
      u.cells.push_back(c);
    updates.push_back(std::move(u));
  }

  // Files.
  const std::string bt = out + ".bt";
  {
    std::ofstream file(bt, std::ios::binary);  // (liboctomap says " done." on stderr)
    if (!file || !tree.writeBinary(file) || !file.flush()) {
      std::fprintf(stderr, "dsp_mine_gen: cannot write %s\n", bt.c_str());
      return 2;
    }
  }
  const double total_s = seconds_since(t0);
  const auto file_bytes = std::filesystem::file_size(bt);
  const auto write_queries = [&](const std::string& path, std::size_t count) {
    std::ofstream f(path);
    f << "# dsp plan --queries: start x y z, goal x y z (cells of the grid dsp reads from " << bt
      << ")\n";
    for (std::size_t i = 0; i < count; ++i) {
      const Query& q = queries[i];
      char m[200];
      std::snprintf(m, sizeof m, "(%.2f, %.2f, %.2f) m -> (%.2f, %.2f, %.2f) m", q.start_m.x,
                    q.start_m.y, q.start_m.z, q.goal_m.x, q.goal_m.y, q.goal_m.z);
      f << "# " << i + 1 << ": " << q.name << "; " << m << "; goal " << state_name(q.goal_state)
        << "\n"
        << format_cell(grid_cell(q.start)) << " " << format_cell(grid_cell(q.goal)) << "\n";
    }
  };
  write_queries(out + ".queries", queries.size());
  write_queries(out + ".robot.queries", 1);
  {
    std::ofstream f(out + ".updates");
    f << "# dsp plan --updates: x y z state (cells of the grid dsp reads from " << bt << ")\n";
    for (std::size_t b = 0; b < updates.size(); ++b) {
      if (b > 0)
        f << "---\n";
      f << "# batch " << b + 1 << ": " << updates[b].what << "\n";
      for (const auto& [c, s] : updates[b].cells)
        f << format_cell(grid_cell(c)) << " " << state_name(s) << "\n";
    }
  }

  const std::uint64_t box_cells = static_cast<std::uint64_t>(n[0]) *
                                  static_cast<std::uint64_t>(n[1]) *
                                  static_cast<std::uint64_t>(n[2]);
  std::array<int, 3> grid_size{};
  for (int a = 0; a < 3; ++a)
    grid_size[static_cast<std::size_t>(a)] = counts.hi[a] - counts.lo[a] + 1;
  nlohmann::json j;
  j["params"] = {{"layout", p.layout},
                 {"box_m", p.box_m},
                 {"resolution_m", p.resolution_m},
                 {"seed", p.seed},
                 {"level_floors_m", p.level_floors_m},
                 {"drift_width_m", p.drift_width_m},
                 {"drift_height_m", p.drift_height_m},
                 {"margin_m", p.margin_m},
                 {"shafts", p.shafts},
                 {"shaft_width_m", p.shaft_width_m},
                 {"sump_m", p.sump_m},
                 {"holes_per_km", p.holes_per_km},
                 {"hole_size_m", p.hole_size_m},
                 {"frontier_x_m", mine.frontier_x()},
                 {"frontier_goal_m", p.frontier_goal_m}};
  if (irregular) {
    j["params"]["grade"] = p.grade;
    j["params"]["decline_radius_m"] = p.decline_radius_m;
    j["params"]["branches_per_level"] = p.branches_per_level;
    j["params"]["cross_cuts_per_level"] = p.cross_cuts_per_level;
    j["params"]["plugs_per_km"] = p.plugs_per_km;
    j["params"]["plug_length_m"] = p.plug_length_m;
  } else {
    j["params"]["junction_spacing_m"] = p.junction_spacing_m;
    j["params"]["jitter_m"] = p.jitter_m;
    j["params"]["loop_fraction"] = p.loop_fraction;
  }
  j["box_cells"] = n;
  j["cells_in_box"] = box_cells;
  j["grid_cells"] = grid_size;
  j["grid_offset_cells"] = offset;
  j["free"] = counts.free;
  j["occupied"] = counts.occupied;
  j["mapped_fraction"] =
      static_cast<double>(counts.free + counts.occupied) / static_cast<double>(box_cells);
  j["drift_length_m"] = mine.layout().drift_length_m;
  j["wall_patches"] = mine.holes().size();
  if (irregular)
    j["plugs"] = mine.plugs().size();
  for (const auto& [key, value] : mine.layout().summary.items())
    j[key] = value;
  j["tree_nodes"] = tree.size();
  j["file"] = bt;
  j["file_bytes"] = file_bytes;
  j["generate_s"] = total_s;
  j["classify_s"] = build_s;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const Query& q = queries[i];
    j["queries"].push_back({{"query", i},
                            {"name", q.name},
                            {"start", grid_cell(q.start)},
                            {"goal", grid_cell(q.goal)},
                            {"start_m", {q.start_m.x, q.start_m.y, q.start_m.z}},
                            {"goal_m", {q.goal_m.x, q.goal_m.y, q.goal_m.z}},
                            {"goal_state", state_name(q.goal_state)}});
  }
  for (std::size_t b = 0; b < updates.size(); ++b)
    j["updates"].push_back(
        {{"batch", b + 1}, {"what", updates[b].what}, {"cells", updates[b].cells.size()}});
  j["files"] = {{"map", bt},
                {"queries", out + ".queries"},
                {"robot_queries", out + ".robot.queries"},
                {"updates", out + ".updates"}};
  std::ofstream(out + ".json") << j.dump(1) << "\n";

  std::printf("%s: %d x %d x %d cells in the box (%.3g M) at %g m; grid %d x %d x %d\n", bt.c_str(),
              n[0], n[1], n[2], static_cast<double>(box_cells) / 1e6, p.resolution_m, grid_size[0],
              grid_size[1], grid_size[2]);
  std::printf(
      "mapped: %llu free, %llu occupied (%.2f%% of the box); %.0f m of drift, %zu wall "
      "patches and %zu plugs unseen\n",
      static_cast<unsigned long long>(counts.free),
      static_cast<unsigned long long>(counts.occupied),
      100.0 * static_cast<double>(counts.free + counts.occupied) / static_cast<double>(box_cells),
      mine.layout().drift_length_m, mine.holes().size(), mine.plugs().size());
  std::printf("file: %llu bytes, %zu tree nodes; generated in %.2f s (classify and build %.2f s)\n",
              static_cast<unsigned long long>(file_bytes), tree.size(), total_s, build_s);
  for (std::size_t i = 0; i < queries.size(); ++i)
    std::printf("query %zu: %s -> %s (%s)\n", i + 1,
                format_cell(grid_cell(queries[i].start)).c_str(),
                format_cell(grid_cell(queries[i].goal)).c_str(), queries[i].name.c_str());
  for (std::size_t b = 0; b < updates.size(); ++b)
    std::printf("update batch %zu: %zu cells: %s\n", b + 1, updates[b].cells.size(),
                updates[b].what.c_str());
  return 0;
}
