// read_map: dispatch by extension to the format readers; errors for unknown or missing files.
#include "dsp/io/map_reader.hpp"

#include <gtest/gtest.h>

#include <string>

#include "io/io_test_util.hpp"

namespace {

using dsp::CellState;
using dsp::OccupancyGrid;
using dsp::io::read_map;
using dsp::test::data;
using dsp::test::expect_failure;
using dsp::test::TempDir;

TEST(ReadMap, SameGridAsTheFormatReaders) {
  const std::string map = data("movingai/2d/den201d.map");
  const std::string map3d = data("movingai/3d/Simple.3dmap");
  const std::string ros = data("rosmap/turtlebot3_world.yaml");
  const auto a = read_map(map);
  const auto b = read_map(map3d);
  const auto c = read_map(ros);
  ASSERT_TRUE(a.ok()) << a.error();
  ASSERT_TRUE(b.ok()) << b.error();
  ASSERT_TRUE(c.ok()) << c.error();
  EXPECT_EQ(a.value(), dsp::io::read_movingai_map(map).value());
  EXPECT_EQ(b.value(), dsp::io::read_movingai_3dmap(map3d).value());
  EXPECT_EQ(c.value(), dsp::io::read_ros_map(ros).value());
  EXPECT_EQ(a.value().geometry().size_x, 37);
  EXPECT_EQ(b.value().geometry().size_z, 105);
  EXPECT_EQ(c.value().geometry().resolution_m, 0.05);
}

TEST(ReadMap, ExtensionIsCaseInsensitive) {
  TempDir dir("dsp_map_reader_");
  const std::string map = "type octile\nheight 1\nwidth 2\nmap\n.@\n";
  const auto upper = read_map(dir.write("UPPER.MAP", map));
  ASSERT_TRUE(upper.ok()) << upper.error();
  EXPECT_EQ(upper.value().count(CellState::occupied), 1u);
  const auto voxels = read_map(dir.write("v.3DMap", "voxel 2 2 2\n1 1 1\n"));
  ASSERT_TRUE(voxels.ok()) << voxels.error();
  EXPECT_EQ(voxels.value().count(CellState::occupied), 1u);

  // .yml is a ROS map too.
  std::string pgm = "P5 2 1 255\n";
  pgm.push_back('\0');
  pgm.push_back(static_cast<char>(254));
  dir.write("r.pgm", pgm);
  const auto yml = read_map(dir.write("r.YML",
                                      "image: r.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 0\n"
                                      "occupied_thresh: 0.65\nfree_thresh: 0.2\n"));
  ASSERT_TRUE(yml.ok()) << yml.error();
  EXPECT_EQ(yml.value().at(dsp::Cell{0, 0, 0}), CellState::occupied);
  EXPECT_EQ(yml.value().at(dsp::Cell{1, 0, 0}), CellState::free);
}

TEST(ReadMap, OctomapExtensionsGoToTheOctomapReader) {
  // Only the dispatch is tested here (the reader has its own tests): a missing .bt or .ot file is
  // an error naming it, not an "unsupported format".
  TempDir dir("dsp_map_reader_");
  for (const char* name : {"missing.bt", "missing.OT"}) {
    SCOPED_TRACE(name);
    const std::string path = dir.path(name);
    const auto r = read_map(path);
    expect_failure(r, path);
    EXPECT_EQ(r.error().find("unsupported"), std::string::npos) << r.error();
  }
}

TEST(ReadMap, UnknownExtensionListsTheSupportedOnes) {
  TempDir dir("dsp_map_reader_");
  for (const char* name : {"map.png", "map.txt", "no_extension", "map.map.bak"}) {
    SCOPED_TRACE(name);
    const std::string path = dir.write(name, "type octile\nheight 1\nwidth 1\nmap\n.\n");
    const auto r = read_map(path);
    expect_failure(r, path, "unsupported");
    for (const char* ext : {".map", ".3dmap", ".yaml", ".yml", ".bt", ".ot"}) {
      EXPECT_NE(r.error().find(ext), std::string::npos) << ext << " in " << r.error();
    }
  }
}

TEST(ReadMap, MissingAndBrokenFilesAreErrors) {
  TempDir dir("dsp_map_reader_");
  const std::string missing = dir.path("missing.map");
  expect_failure(read_map(missing), missing, "no such file");
  const std::string missing_yaml = dir.path("missing.yaml");
  expect_failure(read_map(missing_yaml), missing_yaml);
  const std::string truncated =
      dir.write("truncated.map", "type octile\nheight 5\nwidth 2\nmap\n..\n");
  expect_failure(read_map(truncated), truncated, "truncated");
  const std::string binary = dir.write("garbage.3dmap", std::string("\0\1\2\3\xff", 5));
  expect_failure(read_map(binary), binary, "line 1");
}

TEST(ReadMap, PassesTheGridLimitToEveryReader) {
  const dsp::io::ReadOptions tiny{100};
  for (const std::string& name :
       {data("movingai/2d/den201d.map"), data("movingai/3d/Simple.3dmap"),
        data("rosmap/turtlebot3_world.yaml"), data("octomap/geb079.bt")}) {
    SCOPED_TRACE(name);
    const auto r = read_map(name, tiny);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find("more than the limit of 100 bytes"), std::string::npos) << r.error();
    EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
  }
}

}  // namespace
