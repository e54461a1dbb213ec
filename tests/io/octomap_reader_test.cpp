// read_octomap() checked against liboctomap itself: the expected geometry, cell states, world
// positions and counts are derived here from the tree (loaded with liboctomap directly), never
// pinned as numbers. Every read_octomap() call runs with file descriptors 1 and 2 redirected, to
// check that the reader never prints, whatever the file.
#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <octomap/OcTreeStamped.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "io/io_test_util.hpp"

namespace {

using dsp::Cell;
using dsp::CellState;
using dsp::GridGeometry;
using dsp::OccupancyGrid;
using dsp::Point;
using dsp::test::TempDir;

constexpr unsigned kTreeDepth = 16;

std::string data_path(const std::string& name) {
  return dsp::test::data("octomap/" + name);
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

/// Replaces the first occurrence of `from` in `s`.
std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) {
    s.replace(at, from.size(), to);
  }
  return s;
}

/// Sends file descriptors 1 and 2 (so also std::cout, std::cerr, printf) to a temporary file
/// until finish() or destruction. gtest reports failures on stdout: assert outside the scope.
class OutputCapture {
 public:
  OutputCapture() {
    flush_all();
    sink_ = std::tmpfile();
    if (sink_ == nullptr) {
      return;
    }
    saved_out_ = dup(1);
    saved_err_ = dup(2);
    dup2(fileno(sink_), 1);
    dup2(fileno(sink_), 2);
  }
  ~OutputCapture() { finish(); }
  OutputCapture(const OutputCapture&) = delete;
  OutputCapture& operator=(const OutputCapture&) = delete;

  /// Restores the descriptors and returns what was written meanwhile.
  std::string finish() {
    std::string text;
    if (sink_ == nullptr) {
      return text;
    }
    flush_all();
    dup2(saved_out_, 1);
    dup2(saved_err_, 2);
    close(saved_out_);
    close(saved_err_);
    std::rewind(sink_);
    char buffer[4096];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof(buffer), sink_)) > 0) {
      text.append(buffer, n);
    }
    std::fclose(sink_);
    sink_ = nullptr;
    return text;
  }

 private:
  static void flush_all() {
    std::cout.flush();
    std::cerr.flush();
    std::fflush(stdout);
    std::fflush(stderr);
  }
  std::FILE* sink_ = nullptr;
  int saved_out_ = -1;
  int saved_err_ = -1;
};

/// f() with its output discarded (the test's own liboctomap calls chat on stderr).
template <class F>
auto silently(F&& f) {
  const OutputCapture capture;
  return f();
}

/// The outcome of read_octomap() and what it wrote to stdout/stderr (at the descriptor level).
struct QuietRead {
  std::optional<dsp::io::Result<OccupancyGrid>> result;
  std::string printed;
  bool cerr_restored = false;
};

QuietRead read_quietly(const std::string& path) {
  QuietRead out;
  std::streambuf* const cerr_before = std::cerr.rdbuf();
  OutputCapture capture;
  out.result.emplace(dsp::io::read_octomap(path));
  out.printed = capture.finish();
  out.cerr_restored = std::cerr.rdbuf() == cerr_before;
  return out;
}

/// read_octomap() that must succeed without printing.
OccupancyGrid read_ok(const std::string& path) {
  QuietRead r = read_quietly(path);
  EXPECT_TRUE(r.cerr_restored) << path;
  EXPECT_EQ(r.printed, "") << path;
  if (!r.result->ok()) {
    ADD_FAILURE() << path << ": " << r.result->error();
    return OccupancyGrid{};
  }
  return std::move(r.result->value());
}

/// read_octomap() that must fail with a one-line message naming the file, without printing.
std::string read_fails(const std::string& path) {
  QuietRead r = read_quietly(path);
  EXPECT_TRUE(r.cerr_restored) << path;
  EXPECT_EQ(r.printed, "") << path;
  EXPECT_FALSE(r.result->ok()) << path;
  if (r.result->ok()) {
    return {};
  }
  const std::string& error = r.result->error();
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  return error;
}

std::unique_ptr<octomap::OcTree> load_bt(const std::string& path) {
  auto tree = std::make_unique<octomap::OcTree>(0.1);
  EXPECT_TRUE(silently([&] { return tree->readBinary(path); })) << path;
  return tree;
}

struct KeyBox {
  octomap::OcTreeKey min;
  octomap::OcTreeKey max;
};

/// The voxel keys of the tree's metric bounding box, as the contract derives them: the keys of
/// the centres of the first and last voxels inside getMetricMin() / getMetricMax().
template <class Tree>
KeyBox metric_key_box(Tree& tree) {
  double x0 = 0, y0 = 0, z0 = 0, x1 = 0, y1 = 0, z1 = 0;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  const double h = tree.getResolution() / 2;
  KeyBox box;
  EXPECT_TRUE(tree.coordToKeyChecked(x0 + h, y0 + h, z0 + h, box.min));
  EXPECT_TRUE(tree.coordToKeyChecked(x1 - h, y1 - h, z1 - h, box.max));
  return box;
}

template <class Node>
CellState state_of(const octomap::OccupancyOcTreeBase<Node>& tree, const Node* node) {
  if (node == nullptr) {
    return CellState::unknown;
  }
  return tree.isNodeOccupied(node) ? CellState::occupied : CellState::free;
}

/// Everything the contract says about `grid` as the reading of `tree`.
template <class Tree>
void expect_grid_matches_tree(Tree& tree, const OccupancyGrid& grid, int random_samples,
                              std::size_t leaf_stride) {
  const GridGeometry& g = grid.geometry();
  const double res = tree.getResolution();
  const KeyBox box = metric_key_box(tree);

  // Geometry: the metric bounding box at the tree's resolution.
  ASSERT_EQ(g.resolution_m, res);
  ASSERT_EQ(g.size_x, box.max[0] - box.min[0] + 1);
  ASSERT_EQ(g.size_y, box.max[1] - box.min[1] + 1);
  ASSERT_EQ(g.size_z, box.max[2] - box.min[2] + 1);
  ASSERT_EQ(grid.size(), g.cell_count());
  double mx = 0, my = 0, mz = 0, Mx = 0, My = 0, Mz = 0;
  tree.getMetricMin(mx, my, mz);
  tree.getMetricMax(Mx, My, Mz);
  EXPECT_NEAR(g.origin_m.x, mx, 1e-9);
  EXPECT_NEAR(g.origin_m.y, my, 1e-9);
  EXPECT_NEAR(g.origin_m.z, mz, 1e-9);
  EXPECT_NEAR(g.origin_m.x + g.size_x * res, Mx, 1e-6);
  EXPECT_NEAR(g.origin_m.y + g.size_y * res, My, 1e-6);
  EXPECT_NEAR(g.origin_m.z + g.size_z * res, Mz, 1e-6);

  const auto key_of = [&](const Cell& c) {
    return octomap::OcTreeKey(static_cast<octomap::key_type>(box.min[0] + c.x),
                              static_cast<octomap::key_type>(box.min[1] + c.y),
                              static_cast<octomap::key_type>(box.min[2] + c.z));
  };
  const auto expect_world_matches_key = [&](const Cell& c) {
    const Point p = g.to_world(c);
    const octomap::OcTreeKey k = key_of(c);
    EXPECT_NEAR(p.x, tree.keyToCoord(k[0]), 1e-9);
    EXPECT_NEAR(p.y, tree.keyToCoord(k[1]), 1e-9);
    EXPECT_NEAR(p.z, tree.keyToCoord(k[2]), 1e-9);
  };
  expect_world_matches_key(Cell{0, 0, 0});
  expect_world_matches_key(Cell{g.size_x - 1, g.size_y - 1, g.size_z - 1});

  // Leaves: inside the grid, their voxels carry their state, and their volumes add up.
  std::uint64_t occupied_volume = 0;
  std::uint64_t free_volume = 0;
  std::size_t leaf_index = 0;
  std::size_t leaves_checked = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it, ++leaf_index) {
    const unsigned depth = it.getDepth();
    const std::int32_t side = std::int32_t{1} << (kTreeDepth - depth);
    const octomap::OcTreeKey corner = it.getIndexKey();
    const CellState state = state_of(tree, &*it);
    const std::uint64_t volume = std::uint64_t(side) * std::uint64_t(side) * std::uint64_t(side);
    (state == CellState::occupied ? occupied_volume : free_volume) += volume;
    const Cell first{corner[0] - box.min[0], corner[1] - box.min[1], corner[2] - box.min[2]};
    const Cell last{first.x + side - 1, first.y + side - 1, first.z + side - 1};
    ASSERT_TRUE(g.contains(first) && g.contains(last))
        << "leaf at depth " << depth << " outside the grid";
    // All voxels of every leaf_stride-th leaf and of every leaf larger than 8^3 voxels.
    if (leaf_index % leaf_stride != 0 && side < 8) {
      continue;
    }
    ++leaves_checked;
    for (std::int32_t z = first.z; z <= last.z; ++z) {
      for (std::int32_t y = first.y; y <= last.y; ++y) {
        for (std::int32_t x = first.x; x <= last.x; ++x) {
          if (grid.at(Cell{x, y, z}) != state) {
            ADD_FAILURE() << "voxel (" << x << ", " << y << ", " << z << ") of a depth-" << depth
                          << " leaf has the wrong state";
            return;
          }
        }
      }
    }
  }
  EXPECT_GT(leaves_checked, 0u);
  EXPECT_EQ(grid.count(CellState::occupied), occupied_volume);
  EXPECT_EQ(grid.count(CellState::free), free_volume);
  EXPECT_EQ(grid.count(CellState::unknown), grid.size() - occupied_volume - free_volume);

  // No face of the grid is all unknown padding.
  const auto face_has_known_cell = [&](int axis, std::int32_t at) {
    const std::array<std::int32_t, 3> sizes{g.size_x, g.size_y, g.size_z};
    const int u = (axis + 1) % 3;
    const int v = (axis + 2) % 3;
    for (std::int32_t a = 0; a < sizes[u]; ++a) {
      for (std::int32_t b = 0; b < sizes[v]; ++b) {
        std::array<std::int32_t, 3> c{};
        c[axis] = at;
        c[u] = a;
        c[v] = b;
        if (grid.at(Cell{c[0], c[1], c[2]}) != CellState::unknown) {
          return true;
        }
      }
    }
    return false;
  };
  EXPECT_TRUE(face_has_known_cell(0, 0));
  EXPECT_TRUE(face_has_known_cell(0, g.size_x - 1));
  EXPECT_TRUE(face_has_known_cell(1, 0));
  EXPECT_TRUE(face_has_known_cell(1, g.size_y - 1));
  EXPECT_TRUE(face_has_known_cell(2, 0));
  EXPECT_TRUE(face_has_known_cell(2, g.size_z - 1));

  // Random cells: the state liboctomap gives at the cell's world position.
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<std::size_t> pick(0, grid.size() - 1);
  int known = 0;
  for (int i = 0; i < random_samples; ++i) {
    const Cell c = g.cell(pick(rng));
    const Point p = g.to_world(c);
    const CellState expected = state_of(tree, tree.search(p.x, p.y, p.z));
    ASSERT_EQ(grid.at(c), expected) << "cell (" << c.x << ", " << c.y << ", " << c.z << ")";
    if (expected != CellState::unknown) {
      ++known;
    }
    if (i % 97 == 0) {
      expect_world_matches_key(c);
    }
  }
  if (grid.count(CellState::unknown) < grid.size()) {
    EXPECT_GT(known, 0) << "the random sample never met a known cell";
  }
}

/// A small tree of type Tree with free and occupied voxels at negative and positive coordinates,
/// and pruned leaves above the voxel level.
template <class Tree>
std::unique_ptr<Tree> make_small_tree() {
  auto tree = std::make_unique<Tree>(0.25);
  // An aligned 4 x 4 x 4 block of free voxels (prunes to one depth-14 leaf) and an aligned
  // 8 x 8 x 8 block of occupied voxels (one depth-13 leaf).
  for (int z = 0; z < 4; ++z) {
    for (int y = 0; y < 4; ++y) {
      for (int x = 0; x < 4; ++x) {
        tree->updateNode(octomap::OcTreeKey(static_cast<octomap::key_type>(32752 + x),
                                            static_cast<octomap::key_type>(32764 + y),
                                            static_cast<octomap::key_type>(32768 + z)),
                         false);
      }
    }
  }
  for (int z = 0; z < 8; ++z) {
    for (int y = 0; y < 8; ++y) {
      for (int x = 0; x < 8; ++x) {
        tree->updateNode(octomap::OcTreeKey(static_cast<octomap::key_type>(32776 + x),
                                            static_cast<octomap::key_type>(32760 + y),
                                            static_cast<octomap::key_type>(32760 + z)),
                         true);
      }
    }
  }
  tree->updateNode(octomap::point3d(-3.1f, 1.2f, -0.4f), true);
  tree->updateNode(octomap::point3d(2.6f, -2.2f, 1.9f), false);
  tree->updateNode(octomap::point3d(0.3f, 0.3f, 0.3f), true);
  tree->updateNode(octomap::point3d(0.3f, 0.3f, 0.3f), false);  // decided by log-odds sum
  tree->prune();
  return tree;
}

template <class Tree>
unsigned min_leaf_depth(const Tree& tree) {
  unsigned depth = kTreeDepth;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    depth = std::min(depth, it.getDepth());
  }
  return depth;
}

// ---- the shipped files ------------------------------------------------------------------------

class ShippedBt : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedBt, GridMatchesTheTree) {
  const std::string path = data_path(GetParam());
  const OccupancyGrid grid = read_ok(path);
  ASSERT_GT(grid.size(), 0u);
  const auto tree = load_bt(path);
  ASSERT_GT(tree->getNumLeafNodes(), 0u);
  ASSERT_LT(min_leaf_depth(*tree), kTreeDepth) << "the file should contain pruned leaves";
  expect_grid_matches_tree(*tree, grid, 20000, 101);
}

TEST_P(ShippedBt, OtCopyReadsToTheSameGrid) {
  const std::string path = data_path(GetParam());
  const OccupancyGrid from_bt = read_ok(path);
  const TempDir dir("dsp_octomap_test_");
  const std::string ot = dir.path("copy.ot");
  {
    const auto tree = load_bt(path);
    ASSERT_TRUE(silently([&] { return tree->write(ot); }));
  }
  EXPECT_TRUE(read_ok(ot) == from_bt);
}

TEST_P(ShippedBt, LegacyBinaryLayoutReadsToTheSameGrid) {
  // OctoMap < 1.0 wrote int32 3, the resolution as a double and the node count as uint32, then
  // the same node stream; liboctomap still reads such files.
  const std::string path = data_path(GetParam());
  const std::string bytes = read_bytes(path);
  const std::size_t data_at = bytes.find("\ndata\n");
  ASSERT_NE(data_at, std::string::npos);
  const auto tree = load_bt(path);
  const std::int32_t type = 3;
  const double res = tree->getResolution();
  const auto size = static_cast<std::uint32_t>(tree->size());
  std::string legacy(16, '\0');
  std::memcpy(legacy.data(), &type, 4);
  std::memcpy(legacy.data() + 4, &res, 8);
  std::memcpy(legacy.data() + 12, &size, 4);
  legacy += bytes.substr(data_at + 6);
  const TempDir dir("dsp_octomap_test_");
  const std::string file = dir.path("legacy.bt");
  write_bytes(file, legacy);
  EXPECT_TRUE(read_ok(file) == read_ok(path));
}

INSTANTIATE_TEST_SUITE_P(OctomapReader, ShippedBt,
                         ::testing::Values("geb079.bt", "freiburg1_360.bt"));

TEST(OctomapReader, ColorOcTreeOtOfFreiburgReadsToTheBtGrid) {
  // freiburg1_360.bt names ColorOcTree; its binary stream holds occupancy only, so it loads into
  // a ColorOcTree as well, which then writes a genuine ColorOcTree `.ot` (with colours).
  const std::string path = data_path("freiburg1_360.bt");
  const TempDir dir("dsp_octomap_test_");
  const std::string ot = dir.path("freiburg.ot");
  {
    octomap::ColorOcTree tree(0.1);
    ASSERT_TRUE(silently([&] { return tree.readBinary(path); }));
    ASSERT_TRUE(silently([&] { return tree.write(ot); }));
  }
  ASSERT_NE(read_bytes(ot).find("id ColorOcTree"), std::string::npos);
  EXPECT_TRUE(read_ok(ot) == read_ok(path));
}

// ---- small trees of each supported type -----------------------------------------------------

template <class Tree>
void check_small_tree_ot() {
  const auto tree = make_small_tree<Tree>();
  ASSERT_LT(min_leaf_depth(*tree), 15u) << "pruning should have merged the blocks";
  const TempDir dir("dsp_octomap_test_");
  const std::string ot = dir.path("small.ot");
  ASSERT_TRUE(silently([&] { return tree->write(ot); }));
  const OccupancyGrid grid = read_ok(ot);
  ASSERT_GT(grid.size(), 0u);
  expect_grid_matches_tree(*tree, grid, 5000, 1);
}

TEST(OctomapReader, SmallOcTreeOt) {
  check_small_tree_ot<octomap::OcTree>();
}
TEST(OctomapReader, SmallColorOcTreeOt) {
  check_small_tree_ot<octomap::ColorOcTree>();
}
TEST(OctomapReader, SmallOcTreeStampedOt) {
  check_small_tree_ot<octomap::OcTreeStamped>();
}

TEST(OctomapReader, BtAndOtOfTheSameTreeGiveTheSameGrid) {
  const auto tree = make_small_tree<octomap::OcTree>();
  const TempDir dir("dsp_octomap_test_");
  const std::string ot = dir.path("small.ot");
  const std::string bt = dir.path("small.bt");
  ASSERT_TRUE(silently([&] { return tree->write(ot); }));
  ASSERT_TRUE(silently([&] { return tree->writeBinaryConst(bt); }));
  const OccupancyGrid grid = read_ok(bt);
  EXPECT_TRUE(grid == read_ok(ot));
  expect_grid_matches_tree(*tree, grid, 5000, 1);
}

TEST(OctomapReader, DeprecatedTreeIdOneIsReadAsOcTreeWithoutPrinting) {
  // liboctomap accepts id "1" but warns through fprintf(stderr); read_quietly() checks that
  // nothing reaches the descriptors.
  const auto tree = make_small_tree<octomap::OcTree>();
  std::ostringstream ot;
  std::ostringstream bt;
  ASSERT_TRUE(silently([&] { return tree->write(ot); }));
  ASSERT_TRUE(silently([&] { return tree->writeBinaryConst(bt); }));
  const TempDir dir("dsp_octomap_test_");
  write_bytes(dir.path("small.ot"), ot.str());
  write_bytes(dir.path("one.ot"), replace_once(ot.str(), "\nid OcTree\n", "\nid 1\n"));
  write_bytes(dir.path("one.bt"), replace_once(bt.str(), "\nid OcTree\n", "\nid 1\n"));
  const OccupancyGrid expected = read_ok(dir.path("small.ot"));
  EXPECT_TRUE(read_ok(dir.path("one.ot")) == expected);
  EXPECT_TRUE(read_ok(dir.path("one.bt")) == expected);
}

// ---- broken files -----------------------------------------------------------------------------

TEST(OctomapReader, MissingFileAndDirectoryFail) {
  const TempDir dir("dsp_octomap_test_");
  read_fails(dir.path("does_not_exist.bt"));
  read_fails(dir.path(""));  // the directory itself
}

TEST(OctomapReader, NonOctomapFilesFail) {
  const TempDir dir("dsp_octomap_test_");
  write_bytes(dir.path("empty.bt"), "");
  read_fails(dir.path("empty.bt"));
  write_bytes(dir.path("text.bt"), "hello\nthis is not an octree\n");
  read_fails(dir.path("text.bt"));
  write_bytes(dir.path("text.ot"), "# Octomap OcTree\nid OcTree\n");
  read_fails(dir.path("text.ot"));
  std::mt19937 rng(7);
  std::string noise(4096, '\0');
  for (char& c : noise) {
    c = static_cast<char>(rng() & 0xff);
  }
  write_bytes(dir.path("noise.bt"), noise);
  read_fails(dir.path("noise.bt"));
}

TEST(OctomapReader, BadHeadersFail) {
  const TempDir dir("dsp_octomap_test_");
  const std::string first = "# Octomap OcTree binary file\n";
  const std::pair<const char*, std::string> cases[] = {
      {"no_data.bt", first + "id OcTree\nsize 1\nres 0.1\n"},
      {"no_id.bt", first + "size 1\nres 0.1\ndata\n\x00\x00"},
      {"zero_res.bt", first + "id OcTree\nsize 1\nres 0\ndata\n"},
      {"negative_res.bt", first + "id OcTree\nsize 1\nres -0.1\ndata\n"},
      {"empty_tree.bt", first + "id OcTree\nsize 0\nres 0.1\ndata\n"},
      {"unknown_type.ot", "# Octomap OcTree file\nid FooTree\nsize 1\nres 0.1\ndata\n"},
  };
  for (const auto& [name, bytes] : cases) {
    SCOPED_TRACE(name);
    write_bytes(dir.path(name), bytes);
    read_fails(dir.path(name));
  }
}

TEST(OctomapReader, EmptyTreesWrittenByLiboctomapFail) {
  const TempDir dir("dsp_octomap_test_");
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(silently([&] { return tree.write(dir.path("empty.ot")); }));
  ASSERT_TRUE(silently([&] { return tree.writeBinaryConst(dir.path("empty.bt")); }));
  read_fails(dir.path("empty.ot"));
  read_fails(dir.path("empty.bt"));
}

TEST(OctomapReader, TruncatedFilesFail) {
  const std::string bytes = read_bytes(data_path("geb079.bt"));
  const std::size_t data_at = bytes.find("\ndata\n") + 6;
  ASSERT_GT(data_at, 6u);
  const TempDir dir("dsp_octomap_test_");
  for (const std::size_t cut :
       {std::size_t{20}, data_at - 2, data_at, data_at + 1, bytes.size() / 2, bytes.size() - 1}) {
    SCOPED_TRACE(cut);
    const std::string file = dir.path("cut_" + std::to_string(cut) + ".bt");
    write_bytes(file, bytes.substr(0, cut));
    read_fails(file);
  }

  const auto tree = make_small_tree<octomap::ColorOcTree>();
  std::ostringstream ot;
  ASSERT_TRUE(silently([&] { return tree->write(ot); }));
  const std::string file = dir.path("cut.ot");
  write_bytes(file, ot.str().substr(0, ot.str().size() - 3));
  read_fails(file);
}

TEST(OctomapReader, CorruptNodeStreamsFail) {
  const TempDir dir("dsp_octomap_test_");
  const std::string first = "# Octomap OcTree binary file\nid OcTree\nres 0.1\n";
  // Child 0 "has children" at every level: deeper than the tree's 16 levels.
  std::string deep = first + "size 100\ndata\n";
  for (int i = 0; i < 40; ++i) {
    deep += std::string("\x03\x00", 2);
  }
  write_bytes(dir.path("deep.bt"), deep);
  read_fails(dir.path("deep.bt"));

  // Node count different from the header's.
  const std::string geb = read_bytes(data_path("geb079.bt"));
  const auto tree = load_bt(data_path("geb079.bt"));
  const std::string size_line = "\nsize " + std::to_string(tree->size()) + "\n";
  write_bytes(dir.path("size.bt"),
              replace_once(geb, size_line, "\nsize " + std::to_string(tree->size() + 1) + "\n"));
  read_fails(dir.path("size.bt"));

  // Same for a full `.ot` stream: one node with a child flag at depth 16.
  std::string deep_ot = "# Octomap OcTree file\nid OcTree\nsize 100\nres 0.1\ndata\n";
  for (int i = 0; i < 40; ++i) {
    deep_ot += std::string("\x00\x00\x00\x00\x01", 5);
  }
  write_bytes(dir.path("deep.ot"), deep_ot);
  read_fails(dir.path("deep.ot"));
}

TEST(OctomapReader, HugeExtentIsRefusedWithoutAllocating) {
  // The root's 8 children are occupied leaves of 32768^3 voxels each: a 65536^3 grid.
  const TempDir dir("dsp_octomap_test_");
  const std::string file = dir.path("huge.bt");
  write_bytes(file, "# Octomap OcTree binary file\nid OcTree\nsize 9\nres 0.1\ndata\n\xaa\xaa");
  const std::string error = read_fails(file);
  EXPECT_NE(error.find("the tree's bounding box is 65536 x 65536 x 65536 voxels "
                       "(281474976710656 bytes as a grid), more than a grid can index"),
            std::string::npos)
      << error;
}

TEST(OctomapReader, CustomGridLimitRefusesARealTree) {
  // The limit bounds what the blocks need: the table first, then the blocks the leaves give
  // storage of their own; the error gives the bytes, and that many are exactly enough.
  for (const char* name : {"geb079.bt", "freiburg1_360.bt"}) {
    SCOPED_TRACE(name);
    const std::string path = data_path(name);
    const OccupancyGrid grid = read_ok(path);
    const GridGeometry& g = grid.geometry();
    const std::string box = path + ": the tree's bounding box is " + std::to_string(g.size_x) +
                            " x " + std::to_string(g.size_y) + " x " + std::to_string(g.size_z) +
                            " voxels";
    OutputCapture capture;
    const auto tiny = dsp::io::read_octomap(path, dsp::io::ReadOptions{100});
    ASSERT_FALSE(tiny.ok());
    const std::uint64_t w = dsp::block_side(false);
    const std::uint64_t blocks =
        ((g.size_x + w - 1) / w) * ((g.size_y + w - 1) / w) * ((g.size_z + w - 1) / w);
    EXPECT_EQ(tiny.error(), box + " (" + std::to_string(blocks * 4) +
                                " bytes of block table before any cell is known), more than the "
                                "limit of 100 bytes");
    const auto tables = dsp::io::read_octomap(path, dsp::io::ReadOptions{blocks * 4});
    ASSERT_FALSE(tables.ok());
    const std::string need_text = ", whose known cells need up to ";
    const std::size_t at = tables.error().find(need_text);
    ASSERT_NE(at, std::string::npos) << tables.error();
    const std::uint64_t need = std::stoull(tables.error().substr(at + need_text.size()));
    EXPECT_EQ(tables.error(), box + need_text + std::to_string(need) +
                                  " bytes (blocks of their own and the block table), more than "
                                  "the limit of " +
                                  std::to_string(blocks * 4) + " bytes");
    const auto exact = dsp::io::read_octomap(path, dsp::io::ReadOptions{need});
    const auto below = dsp::io::read_octomap(path, dsp::io::ReadOptions{need - 1});
    EXPECT_EQ(capture.finish(), "");
    ASSERT_TRUE(exact.ok()) << exact.error();
    EXPECT_TRUE(exact.value() == grid);
    EXPECT_GE(need, exact.value().memory_bytes());  // an upper bound of what the grid takes
    ASSERT_FALSE(below.ok());
    EXPECT_NE(below.error().find("more than the limit of " + std::to_string(need - 1) + " bytes"),
              std::string::npos)
        << below.error();
  }
}

TEST(OctomapReader, RandomlyDamagedFilesNeverCrashOrPrint) {
  const std::string bytes = read_bytes(data_path("geb079.bt"));
  const std::size_t data_at = bytes.find("\ndata\n") + 6;
  const TempDir dir("dsp_octomap_test_");
  std::mt19937 rng(99);
  for (int round = 0; round < 12; ++round) {
    std::string damaged = bytes;
    std::uniform_int_distribution<std::size_t> where(round % 3 == 0 ? 0 : data_at,
                                                     damaged.size() - 1);
    for (int flips = 0; flips < 1 + round; ++flips) {
      damaged[where(rng)] = static_cast<char>(rng() & 0xff);
    }
    const std::string file = dir.path("damaged_" + std::to_string(round) + ".bt");
    write_bytes(file, damaged);
    QuietRead r = read_quietly(file);
    EXPECT_EQ(r.printed, "") << file;
    EXPECT_TRUE(r.cerr_restored);
    if (r.result->ok()) {
      EXPECT_TRUE(r.result->value().geometry().valid());
    } else {
      EXPECT_NE(r.result->error().find(file), std::string::npos) << r.result->error();
    }
  }
}

}  // namespace
