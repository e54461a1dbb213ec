// The OctoMap decoder (read_octomap(), decode_octomap_message()) against the oracle: the
// liboctomap-based path dsp used before (detail::parse_octomap_with_liboctomap), on the shipped
// files and on a few hundred random trees built here with liboctomap (OcTree, ColorOcTree,
// OcTreeStamped; random rays, points, aligned blocks and log-odds; pruned or not; several
// resolutions and positions), written as `.bt` and `.ot` files and as message bodies (what
// octomap_msgs puts in a message: writeBinaryData() / writeData()). Equal means OccupancyGrid's
// operator==: the same geometry (sizes, resolution, origin, bit for bit) and every cell.
#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <octomap/OcTreeStamped.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "../../src/io/octomap_oracle.hpp"
#include "../../src/io/parse.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/octomap_message.hpp"
#include "io/io_test_util.hpp"

namespace {

using dsp::Cell;
using dsp::CellState;
using dsp::OccupancyGrid;
using dsp::io::OctomapMessage;
using dsp::io::Result;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Keeps std::cout and std::cerr quiet while liboctomap (called by the test itself) chats.
class QuietCerr {
 public:
  QuietCerr()
      : previous_err_(std::cerr.rdbuf(sink_.rdbuf())),
        previous_out_(std::cout.rdbuf(sink_.rdbuf())) {}
  ~QuietCerr() {
    std::cerr.rdbuf(previous_err_);
    std::cout.rdbuf(previous_out_);
  }
  QuietCerr(const QuietCerr&) = delete;
  QuietCerr& operator=(const QuietCerr&) = delete;

 private:
  std::ostringstream sink_;
  std::streambuf* previous_err_;
  std::streambuf* previous_out_;
};

/// Where two results differ, or "" when they are equal (both grids, equal; or both errors).
std::string difference(const Result<OccupancyGrid>& a, const Result<OccupancyGrid>& b) {
  if (a.ok() != b.ok()) {
    return std::string("one fails, the other not: ") + (a.ok() ? b.error() : a.error());
  }
  if (!a.ok()) {
    return "";
  }
  const OccupancyGrid& ga = a.value();
  const OccupancyGrid& gb = b.value();
  const auto geometry_text = [](const OccupancyGrid& g) {
    std::ostringstream out;
    out.precision(17);
    const dsp::GridGeometry& geo = g.geometry();
    out << size_string(geo) << " at " << geo.resolution_m << " m, origin (" << geo.origin_m.x
        << ", " << geo.origin_m.y << ", " << geo.origin_m.z << ")";
    return out.str();
  };
  if (!(ga.geometry() == gb.geometry())) {
    return "geometry " + geometry_text(ga) + " vs " + geometry_text(gb);
  }
  for (std::size_t i = 0; i < ga.size(); ++i) {
    if (ga[i] != gb[i]) {
      const Cell c = ga.geometry().cell(i);
      return "cell " + to_string(c, true) + ": " + std::to_string(static_cast<int>(ga[i])) +
             " vs " + std::to_string(static_cast<int>(gb[i]));
    }
  }
  return "";
}

/// The `.bt` file, `.ot` file and both message bodies of one tree.
struct Encoded {
  std::string type;
  double resolution = 0.0;
  std::string bt;
  std::string ot;
  std::string binary_data;
  std::string full_data;
};

template <class Tree>
Encoded encode(const Tree& tree) {
  const QuietCerr quiet;
  Encoded e;
  e.type = tree.getTreeType();
  e.resolution = tree.getResolution();
  std::ostringstream bt;
  std::ostringstream ot;
  std::ostringstream binary_data;
  std::ostringstream full_data;
  EXPECT_TRUE(tree.writeBinaryConst(bt));
  EXPECT_TRUE(tree.write(ot));
  tree.writeBinaryData(binary_data);
  tree.writeData(full_data);
  e.bt = bt.str();
  e.ot = ot.str();
  e.binary_data = binary_data.str();
  e.full_data = full_data.str();
  return e;
}

/// The resolution a file's header announces.
double header_resolution(const std::string& file) {
  const std::size_t at = file.find("\nres ");
  EXPECT_NE(at, std::string::npos);
  return at == std::string::npos ? 0.0 : std::stod(file.substr(at + 5, 40));
}

/// Every way of reading the tree gives the oracle's grid; returns the number of leaf cells it
/// knows (so callers can check the tree was not trivial).
std::size_t expect_all_readings_agree(const Encoded& e, const std::string& what) {
  SCOPED_TRACE(what + " (" + e.type + ", resolution " + std::to_string(e.resolution) + ")");
  const auto oracle_bt = dsp::io::detail::parse_octomap_with_liboctomap(e.bt, "tree.bt");
  const auto oracle_ot = dsp::io::detail::parse_octomap_with_liboctomap(e.ot, "tree.ot");
  EXPECT_TRUE(oracle_bt.ok()) << oracle_bt.error();
  EXPECT_TRUE(oracle_ot.ok()) << oracle_ot.error();
  if (!oracle_bt.ok()) {
    return 0;
  }
  EXPECT_EQ(difference(dsp::io::detail::parse_octomap(e.bt, "tree.bt"), oracle_bt), "");
  EXPECT_EQ(difference(dsp::io::detail::parse_octomap(e.ot, "tree.ot"), oracle_ot), "");
  // The binary and the full stream of one tree hold the same leaves and states.
  EXPECT_EQ(difference(oracle_ot, oracle_bt), "");
  // A file's header holds the resolution in 6 digits, a message the exact double: the messages
  // of "the same file" carry the file's resolution.
  const double file_resolution = header_resolution(e.bt);
  EXPECT_EQ(file_resolution, header_resolution(e.ot));
  const OctomapMessage binary{e.type, file_resolution, true, e.binary_data};
  const OctomapMessage full{e.type, file_resolution, false, e.full_data};
  EXPECT_EQ(difference(dsp::io::decode_octomap_message(binary, "/octomap_binary"), oracle_bt), "");
  EXPECT_EQ(difference(dsp::io::decode_octomap_message(full, "/octomap_full"), oracle_ot), "");
  const OccupancyGrid& grid = oracle_bt.value();
  return grid.size() - grid.count(CellState::unknown);
}

void expect_one_line_error(const Result<OccupancyGrid>& r, const std::string& name,
                           const std::string& containing) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().rfind(name + ": ", 0), 0u) << r.error();
  EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
  EXPECT_NE(r.error().find(containing), std::string::npos) << r.error();
}

// ---- random trees -------------------------------------------------------------------------------

/// A random tree: scans (rays from a sensor origin, free along the ray, occupied at the end),
/// single voxels set free or occupied, aligned blocks set to a saturated value (which pruning
/// merges into one leaf at a higher level), and voxels set to raw log-odds around the threshold
/// (0, -0, tiny values). Centred anywhere from the origin to near the edge of the key space.
template <class Tree>
std::unique_ptr<Tree> random_tree(std::mt19937& rng, double resolution, bool prune) {
  auto tree = std::make_unique<Tree>(resolution);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double key_extent = 32768.0 * resolution;  // metres from the origin to the key space's edge
  const double span = 40.0 * resolution;           // size of the region the tree covers
  // The region's centre: near the origin mostly, sometimes far out (up to just inside the edge).
  const double reach = unit(rng) < 0.7 ? 3.0 * span : key_extent - 2.0 * span;
  const auto coordinate = [&] { return (2.0 * unit(rng) - 1.0) * reach; };
  const octomap::point3d centre(static_cast<float>(coordinate()), static_cast<float>(coordinate()),
                                static_cast<float>(coordinate()));
  const auto near_centre = [&] {
    return centre + octomap::point3d(static_cast<float>((unit(rng) - 0.5) * span),
                                     static_cast<float>((unit(rng) - 0.5) * span),
                                     static_cast<float>((unit(rng) - 0.5) * span));
  };
  const int scans = std::uniform_int_distribution<int>(0, 3)(rng);
  for (int s = 0; s < scans; ++s) {
    octomap::Pointcloud cloud;
    const int points = std::uniform_int_distribution<int>(5, 60)(rng);
    for (int p = 0; p < points; ++p) {
      cloud.push_back(near_centre());
    }
    tree->insertPointCloud(cloud, near_centre(), span, unit(rng) < 0.5, unit(rng) < 0.5);
  }
  const int voxels = std::uniform_int_distribution<int>(1, 80)(rng);
  for (int v = 0; v < voxels; ++v) {
    tree->updateNode(near_centre(), unit(rng) < 0.5);
  }
  const int blocks = std::uniform_int_distribution<int>(0, 4)(rng);
  for (int b = 0; b < blocks; ++b) {
    octomap::OcTreeKey corner;
    if (!tree->coordToKeyChecked(near_centre(), corner)) {
      continue;
    }
    const int level = std::uniform_int_distribution<int>(1, 4)(rng);
    const unsigned side = 1u << level;
    for (unsigned a = 0; a < 3; ++a) {
      corner[a] = static_cast<octomap::key_type>(corner[a] & ~(side - 1));
    }
    const float value =
        unit(rng) < 0.5 ? tree->getClampingThresMaxLog() : tree->getClampingThresMinLog();
    for (unsigned z = 0; z < side; ++z) {
      for (unsigned y = 0; y < side; ++y) {
        for (unsigned x = 0; x < side; ++x) {
          tree->setNodeValue(octomap::OcTreeKey(static_cast<octomap::key_type>(corner[0] + x),
                                                static_cast<octomap::key_type>(corner[1] + y),
                                                static_cast<octomap::key_type>(corner[2] + z)),
                             value);
        }
      }
    }
  }
  const float thresholds[] = {0.0f, -0.0f, 1e-7f, -1e-7f, 0.4f, -0.4f};
  for (const float value : thresholds) {
    if (unit(rng) < 0.5) {
      tree->setNodeValue(near_centre(), value);
    }
  }
  if constexpr (std::is_same_v<Tree, octomap::ColorOcTree>) {
    for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
      if (unit(rng) < 0.3) {
        it->setColor(static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()),
                     static_cast<std::uint8_t>(rng()));
      }
    }
  }
  if constexpr (std::is_same_v<Tree, octomap::OcTreeStamped>) {
    tree->updateNode(near_centre(), true);
    tree->degradeOutdatedNodes(0);  // touches the time stamps (not written to files)
  }
  if (prune) {
    tree->prune();
  }
  return tree;
}

template <class Tree>
void check_random_trees(unsigned seed, int count) {
  std::mt19937 rng(seed);
  const double resolutions[] = {0.05, 0.1, 0.2, 0.25, 1.0 / 3.0, 1.0};
  std::size_t known = 0;
  int pruned_leaves_above_voxels = 0;
  for (int i = 0; i < count; ++i) {
    const double res = resolutions[static_cast<std::size_t>(i) % std::size(resolutions)];
    const bool prune = i % 4 != 3;
    const auto tree = random_tree<Tree>(rng, res, prune);
    if (tree->size() == 0) {
      continue;
    }
    for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
      if (it.getDepth() < 16) {
        ++pruned_leaves_above_voxels;
        break;
      }
    }
    known += expect_all_readings_agree(encode(*tree), "tree " + std::to_string(i));
  }
  EXPECT_GT(known, 0u);
  // The trees must exercise leaves above the voxel level (pruned blocks).
  EXPECT_GT(pruned_leaves_above_voxels, count / 2);
}

TEST(OctomapDecoderOracle, RandomOcTrees) {
  check_random_trees<octomap::OcTree>(11, 120);
}

TEST(OctomapDecoderOracle, RandomColorOcTrees) {
  check_random_trees<octomap::ColorOcTree>(12, 90);
}

TEST(OctomapDecoderOracle, RandomOcTreeStampedTrees) {
  check_random_trees<octomap::OcTreeStamped>(13, 90);
}

// ---- the shipped files --------------------------------------------------------------------------

class ShippedOctomap : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedOctomap, FileAndMessageGiveTheOraclesGrid) {
  const std::string path = dsp::test::data(std::string("octomap/") + GetParam());
  const std::string bytes = read_bytes(path);
  const auto oracle = dsp::io::detail::parse_octomap_with_liboctomap(bytes, path);
  ASSERT_TRUE(oracle.ok()) << oracle.error();
  const auto decoded = dsp::io::read_octomap(path);
  EXPECT_EQ(difference(decoded, oracle), "");

  // The message a mapper would publish for the same tree (octomap_msgs::binaryMapToMsg: the tree
  // type, its resolution and writeBinaryData()), and the full message of the tree.
  octomap::OcTree tree(0.1);
  {
    const QuietCerr quiet;
    std::istringstream in(bytes);
    ASSERT_TRUE(tree.readBinary(in));
  }
  Encoded e = encode(tree);
  // The file's node stream is the message's data, byte for byte.
  ASSERT_GE(bytes.size(), e.binary_data.size());
  EXPECT_TRUE(std::string_view(bytes).ends_with(e.binary_data));
  const OctomapMessage binary{"ColorOcTree", tree.getResolution(), true, e.binary_data};
  EXPECT_EQ(difference(dsp::io::decode_octomap_message(binary, "/octomap_binary"), decoded), "");
  const OctomapMessage full{"OcTree", tree.getResolution(), false, e.full_data};
  EXPECT_EQ(difference(dsp::io::decode_octomap_message(full, "/octomap_full"), decoded), "");
  EXPECT_GT(expect_all_readings_agree(e, GetParam()), 0u);
}

INSTANTIATE_TEST_SUITE_P(OctomapDecoder, ShippedOctomap,
                         ::testing::Values("geb079.bt", "freiburg1_360.bt"));

// ---- damaged streams: the decoder fails exactly when the oracle does, else agrees ---------------

TEST(OctomapDecoderOracle, DamagedStreamsFailOrAgreeWithTheOracle) {
  // A damaged stream can describe big leaves: a low limit keeps both readers' grids small.
  const dsp::io::ReadOptions options{std::uint64_t{1} << 24};
  std::mt19937 rng(21);
  int failures = 0;
  int successes = 0;
  for (int i = 0; i < 60; ++i) {
    const Encoded e = i % 2 == 0 ? encode(*random_tree<octomap::OcTree>(rng, 0.2, true))
                                 : encode(*random_tree<octomap::ColorOcTree>(rng, 0.1, true));
    for (const std::string* file : {&e.bt, &e.ot}) {
      const std::size_t data_at = file->find("\ndata\n") + 6;
      ASSERT_GT(data_at, 6u);
      std::string damaged = *file;
      std::uniform_int_distribution<std::size_t> where(data_at, damaged.size() - 1);
      if (rng() % 3 == 0) {
        damaged.resize(where(rng));
      } else {
        for (int flips = 1 + static_cast<int>(rng() % 4); flips > 0; --flips) {
          damaged[where(rng)] = static_cast<char>(rng());
        }
      }
      const auto oracle =
          dsp::io::detail::parse_octomap_with_liboctomap(damaged, "damaged", options);
      const auto decoded = dsp::io::detail::parse_octomap(damaged, "damaged", options);
      EXPECT_EQ(difference(decoded, oracle), "") << "case " << i;
      (oracle.ok() ? successes : failures) += 1;
    }
  }
  // Both outcomes must occur for the comparison to mean something.
  EXPECT_GT(failures, 0);
  EXPECT_GT(successes, 0);
}

TEST(OctomapDecoderOracle, NodesWithoutChildrenAreLeavesAsInLiboctomap) {
  // Streams liboctomap never writes but reads: a binary inner node whose two code bytes are zero
  // (it becomes a free leaf), and full-stream leaves whose log-odds are -0 (occupied: >= 0) and
  // NaN (free). Each is a chain of first children down to depth 14 or 15.
  std::string bt = "# Octomap OcTree binary file\nid OcTree\nsize 17\nres 0.1\ndata\n";
  for (int depth = 0; depth < 14; ++depth) {
    bt += std::string("\x03\x00", 2);  // child 0 inner
  }
  bt += std::string("\x0b\x00", 2);  // depth 14: child 0 inner, child 1 an occupied leaf
  bt += std::string("\x00\x00", 2);  // depth 15: the inner child 0, without children
  const auto decoded_bt = dsp::io::detail::parse_octomap(bt, "odd.bt");
  EXPECT_EQ(difference(decoded_bt, dsp::io::detail::parse_octomap_with_liboctomap(bt, "odd.bt")),
            "");
  ASSERT_TRUE(decoded_bt.ok()) << decoded_bt.error();
  EXPECT_EQ(size_string(decoded_bt.value().geometry()), "4 x 2 x 2");
  EXPECT_EQ(decoded_bt.value().count(CellState::free), 8u);
  EXPECT_EQ(decoded_bt.value().count(CellState::occupied), 8u);

  std::string ot = "# Octomap OcTree file\nid OcTree\nsize 18\nres 0.1\ndata\n";
  const std::string one("\x00\x00\x80\x3f", 4);
  for (int depth = 0; depth < 15; ++depth) {
    ot += one + std::string("\x01", 1);  // child 0
  }
  ot += one + std::string("\x03", 1);                               // depth 15: children 0 and 1
  ot += std::string("\x00\x00\x00\x80", 4) + std::string(1, '\0');  // -0: occupied
  ot += std::string("\x00\x00\xc0\x7f", 4) + std::string(1, '\0');  // NaN: free
  const auto decoded_ot = dsp::io::detail::parse_octomap(ot, "odd.ot");
  EXPECT_EQ(difference(decoded_ot, dsp::io::detail::parse_octomap_with_liboctomap(ot, "odd.ot")),
            "");
  ASSERT_TRUE(decoded_ot.ok()) << decoded_ot.error();
  EXPECT_EQ(size_string(decoded_ot.value().geometry()), "2 x 1");  // one layer: a 2D grid
  EXPECT_EQ(decoded_ot.value().at(Cell{0, 0, 0}), CellState::occupied);
  EXPECT_EQ(decoded_ot.value().at(Cell{1, 0, 0}), CellState::free);

  // A root without children is a leaf of the whole key space: refused as too big by both.
  const std::string root =
      "# Octomap OcTree file\nid OcTree\nsize 1\nres 0.1\ndata\n" + one + std::string(1, '\0');
  const auto decoded_root = dsp::io::detail::parse_octomap(root, "root.ot");
  EXPECT_EQ(
      difference(decoded_root, dsp::io::detail::parse_octomap_with_liboctomap(root, "root.ot")),
      "");
  expect_one_line_error(decoded_root, "root.ot", "65536 x 65536 x 65536 voxels");
}

// ---- the message entry point's own contract -----------------------------------------------------

/// A small tree for the message tests.
std::unique_ptr<octomap::OcTree> small_tree() {
  auto tree = std::make_unique<octomap::OcTree>(0.2);
  for (int i = 0; i < 30; ++i) {
    tree->updateNode(
        octomap::point3d(0.1f * static_cast<float>(i % 7), -0.3f * static_cast<float>(i % 5),
                         0.2f * static_cast<float>(i % 3)),
        i % 3 == 0);
  }
  tree->prune();
  return tree;
}

TEST(OctomapMessage, BinaryStreamsAreReadWhateverTheTreeType) {
  const Encoded e = encode(*small_tree());
  const auto expected = dsp::io::detail::parse_octomap(e.bt, "small.bt");
  ASSERT_TRUE(expected.ok()) << expected.error();
  for (const std::string_view id :
       {"OcTree", "ColorOcTree", "OcTreeStamped", "SomeOtherTree", ""}) {
    const OctomapMessage m{id, e.resolution, true, e.binary_data};
    EXPECT_EQ(difference(dsp::io::decode_octomap_message(m, "/map"), expected), "") << id;
  }
}

TEST(OctomapMessage, FullStreamsOfUnknownTreeTypesAreRefusedByName) {
  const Encoded e = encode(*small_tree());
  const OctomapMessage m{"CountingOcTree", e.resolution, false, e.full_data};
  expect_one_line_error(dsp::io::decode_octomap_message(m, "/map"), "/map",
                        "unsupported OctoMap tree type 'CountingOcTree'");
}

TEST(OctomapMessage, BadMessagesFailWithOneLine) {
  const Encoded e = encode(*small_tree());
  const std::string name = "/octomap_binary";
  for (const double res : {0.0, -0.1, std::nan(""), HUGE_VAL}) {
    const OctomapMessage m{"OcTree", res, true, e.binary_data};
    expect_one_line_error(dsp::io::decode_octomap_message(m, name), name, "resolution");
  }
  expect_one_line_error(
      dsp::io::decode_octomap_message(OctomapMessage{"OcTree", 0.2, true, ""}, name), name,
      "empty");
  for (const bool binary : {true, false}) {
    const std::string& data = binary ? e.binary_data : e.full_data;
    for (const std::size_t cut : {std::size_t{1}, data.size() / 2, data.size() - 1}) {
      const OctomapMessage m{"OcTree", 0.2, binary, std::string_view(data).substr(0, cut)};
      expect_one_line_error(dsp::io::decode_octomap_message(m, name), name, "ends early");
    }
  }
}

TEST(OctomapMessage, BytesAfterTheTreeAreIgnored) {
  const Encoded e = encode(*small_tree());
  const auto expected = dsp::io::detail::parse_octomap(e.bt, "small.bt");
  ASSERT_TRUE(expected.ok());
  const std::string padded = e.binary_data + std::string("\xff\xff\x03", 3);
  const OctomapMessage m{"OcTree", e.resolution, true, padded};
  EXPECT_EQ(difference(dsp::io::decode_octomap_message(m, "/map"), expected), "");
}

TEST(OctomapMessage, GridLimitIsAppliedBeforeAllocating) {
  const Encoded e = encode(*small_tree());
  const OctomapMessage m{"OcTree", e.resolution, true, e.binary_data};
  const auto full_size = dsp::io::decode_octomap_message(m, "/map");
  ASSERT_TRUE(full_size.ok()) << full_size.error();
  // The limit bounds what the blocks need; a limit of one byte is refused, saying how many bytes
  // the blocks need (after the table's, which a one-byte limit refuses first).
  const auto one = dsp::io::decode_octomap_message(m, "/map", dsp::io::ReadOptions{1});
  ASSERT_FALSE(one.ok());
  EXPECT_NE(one.error().find("bytes of block table before any cell is known), more than the "
                             "limit of 1 bytes"),
            std::string::npos)
      << one.error();
  std::uint64_t limit = 1;
  std::string error = one.error();
  const std::string need_text = "need up to ";
  for (int step = 0; step < 2 && error.find(need_text) == std::string::npos; ++step) {
    const std::size_t open = error.find(" (");
    ASSERT_NE(open, std::string::npos) << error;
    limit = std::stoull(error.substr(open + 2));  // the table's bytes
    const auto r = dsp::io::decode_octomap_message(m, "/map", dsp::io::ReadOptions{limit});
    ASSERT_FALSE(r.ok());
    error = r.error();
  }
  const std::size_t at = error.find(need_text);
  ASSERT_NE(at, std::string::npos) << error;
  const std::uint64_t need = std::stoull(error.substr(at + need_text.size()));
  EXPECT_TRUE(dsp::io::decode_octomap_message(m, "/map", dsp::io::ReadOptions{need}).ok());
  expect_one_line_error(dsp::io::decode_octomap_message(m, "/map", dsp::io::ReadOptions{need - 1}),
                        "/map", "more than the limit of " + std::to_string(need - 1) + " bytes");
}

}  // namespace
