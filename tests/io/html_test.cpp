// dsp::io::write_html: the page's data read back from the file and compared, block by block and
// stage by stage, with the rules of dsp/io/html.hpp computed here straight from their
// definitions (a brute-force risk, the six faces of every block), on random 2D and 3D grids.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "dsp/io/html.hpp"

namespace {

using dsp::Cell;
using dsp::CellState;
using dsp::CostParams;
using dsp::GridGeometry;
using dsp::OccupancyGrid;
using Blocks = std::map<std::uint32_t, std::uint8_t>;

std::string temp_file(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("dsp_html_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

/// The JSON inside <script id="dsp-data">.
nlohmann::json page_data(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  const std::string page{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::string open = "<script type=\"application/json\" id=\"dsp-data\">";
  const auto a = page.find(open);
  const auto b = page.find("</script>", a);
  EXPECT_NE(a, std::string::npos);
  return nlohmann::json::parse(page.substr(a + open.size(), b - a - open.size()));
}

std::vector<std::uint8_t> unbase64(const std::string& s) {
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (const char c : s) {
    int v = -1;
    if (c >= 'A' && c <= 'Z')
      v = c - 'A';
    else if (c >= 'a' && c <= 'z')
      v = c - 'a' + 26;
    else if (c >= '0' && c <= '9')
      v = c - '0' + 52;
    else if (c == '+')
      v = 62;
    else if (c == '/')
      v = 63;
    if (v < 0)
      continue;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xff));
    }
  }
  return out;
}

/// Applies a layer's {n, idx (varint deltas), val} to `m` (value 0 removes).
void apply(Blocks& m, const nlohmann::json& c) {
  const std::vector<std::uint8_t> idx = unbase64(c["idx"]);
  const std::vector<std::uint8_t> val = unbase64(c["val"]);
  const std::size_t n = c["n"];
  ASSERT_EQ(val.size(), n);
  std::size_t p = 0;
  std::uint64_t index = 0;
  for (std::size_t k = 0; k < n; ++k) {
    std::uint64_t delta = 0;
    int shift = 0;
    std::uint8_t b = 0;
    do {
      ASSERT_LT(p, idx.size());
      b = idx[p++];
      delta |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      shift += 7;
    } while ((b & 0x80) != 0);
    if (k > 0) {
      ASSERT_GT(delta, 0u) << "indices must increase";
    }
    index += delta;
    if (val[k] == 0)
      m.erase(static_cast<std::uint32_t>(index));
    else
      m[static_cast<std::uint32_t>(index)] = val[k];
  }
  EXPECT_EQ(p, idx.size());
}

/// C_r of a cell, by brute force over every occupied cell of the grid.
double brute_risk(const OccupancyGrid& g, const Cell& v, const CostParams& p) {
  const GridGeometry& geo = g.geometry();
  const std::int32_t r = p.risk_radius_cells;
  double best = 0.0;
  double nearest = INFINITY;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (g[i] != CellState::occupied)
      continue;
    const Cell o = geo.cell(i);
    const std::int32_t dx = o.x - v.x, dy = o.y - v.y, dz = o.z - v.z;
    const std::int32_t d2 = dx * dx + dy * dy + dz * dz;
    if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) <= r)
      best = std::max(best, p.unknown_cost / (d2 + 2.0));
    nearest = std::min(nearest, std::sqrt(static_cast<double>(d2)));
  }
  if (p.risk_formula == dsp::RiskFormula::paper)
    return nearest < r ? p.unknown_cost / (nearest + 1.0) : 0.0;
  return best;
}

int risk_byte(double risk, const CostParams& p) {
  if (!(risk > 0.0))
    return 0;
  const double t = std::min(1.0, risk / (p.unknown_cost / 2.0));
  return static_cast<int>(std::clamp(std::ceil(255.0 * t), 1.0, 255.0));
}

struct Expected {
  Blocks occupied, risk, unknown;
};

/// The drawn blocks of each layer at block sizes bo, br, bu, from html.hpp's rules.
Expected expected(const OccupancyGrid& g, const CostParams& p, std::int32_t bo, std::int32_t br,
                  std::int32_t bu) {
  const GridGeometry& geo = g.geometry();
  const bool three_d = !geo.is_2d();
  Expected e;
  const auto blocks_of = [&](std::int32_t b, auto&& visit) {
    const std::int32_t bz = three_d ? b : 1;
    const std::int32_t nx = (geo.size_x + b - 1) / b, ny = (geo.size_y + b - 1) / b;
    const std::int32_t nz = three_d ? (geo.size_z + b - 1) / b : 1;
    for (std::int32_t k = 0; k < nz; ++k)
      for (std::int32_t j = 0; j < ny; ++j)
        for (std::int32_t i = 0; i < nx; ++i)
          visit(i, j, k, nx, ny, nz, bz);
  };
  // Which states a block holds: bit 1 occupied, bit 2 free; -1 outside the grid.
  const auto block_state = [&](std::int32_t b, std::int32_t i, std::int32_t j, std::int32_t k) {
    const std::int32_t bz = three_d ? b : 1;
    if (i < 0 || j < 0 || k < 0 || i * b >= geo.size_x || j * b >= geo.size_y ||
        k * bz >= geo.size_z)
      return -1;
    int s = 0;
    for (std::int32_t z = k * bz; z < std::min(geo.size_z, (k + 1) * bz); ++z)
      for (std::int32_t y = j * b; y < std::min(geo.size_y, (j + 1) * b); ++y)
        for (std::int32_t x = i * b; x < std::min(geo.size_x, (i + 1) * b); ++x) {
          const CellState c = g.at(Cell{x, y, z});
          s |= c == CellState::occupied ? 1 : c == CellState::free ? 2 : 0;
        }
    return s;
  };
  const int faces[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const auto index = [](std::int32_t i, std::int32_t j, std::int32_t k, std::int32_t nx,
                        std::int32_t ny) {
    return static_cast<std::uint32_t>(i + nx * (j + ny * k));
  };
  blocks_of(bo, [&](std::int32_t i, std::int32_t j, std::int32_t k, std::int32_t nx,
                    std::int32_t ny, std::int32_t, std::int32_t) {
    if ((block_state(bo, i, j, k) & 1) == 0)
      return;
    bool seen = !three_d;
    for (const auto& f : faces) {
      const int n = block_state(bo, i + f[0], j + f[1], k + f[2]);
      seen = seen || n < 0 || (n & 1) == 0;
    }
    if (seen)
      e.occupied[index(i, j, k, nx, ny)] = 1;
  });
  blocks_of(bu, [&](std::int32_t i, std::int32_t j, std::int32_t k, std::int32_t nx,
                    std::int32_t ny, std::int32_t, std::int32_t) {
    if (block_state(bu, i, j, k) != 0)
      return;
    bool seen = !three_d;
    for (const auto& f : faces)
      seen = seen || block_state(bu, i + f[0], j + f[1], k + f[2]) == 2;
    if (seen)
      e.unknown[index(i, j, k, nx, ny)] = 1;
  });
  if (p.risk_radius_cells > 0) {
    blocks_of(br, [&](std::int32_t i, std::int32_t j, std::int32_t k, std::int32_t nx,
                      std::int32_t ny, std::int32_t, std::int32_t bz) {
      int best = 0;
      for (std::int32_t z = k * bz; z < std::min(geo.size_z, (k + 1) * bz); ++z)
        for (std::int32_t y = j * br; y < std::min(geo.size_y, (j + 1) * br); ++y)
          for (std::int32_t x = i * br; x < std::min(geo.size_x, (i + 1) * br); ++x)
            if (g.at(Cell{x, y, z}) == CellState::free)
              best = std::max(best, risk_byte(brute_risk(g, Cell{x, y, z}, p), p));
      if (best > 0)
        e.risk[index(i, j, k, nx, ny)] = static_cast<std::uint8_t>(best);
    });
  }
  return e;
}

OccupancyGrid random_grid(const GridGeometry& geo, std::mt19937& rng, double p_occupied,
                          double p_unknown) {
  OccupancyGrid g(geo, CellState::free);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double x = u(rng);
    g.set(geo.cell(i), x < p_occupied               ? CellState::occupied
                       : x < p_occupied + p_unknown ? CellState::unknown
                                                    : CellState::free);
  }
  return g;
}

void expect_layers(const Expected& e, const Blocks& occupied, const Blocks& risk,
                   const Blocks& unknown) {
  EXPECT_EQ(occupied, e.occupied);
  EXPECT_EQ(unknown, e.unknown);
  ASSERT_EQ(risk.size(), e.risk.size());
  for (const auto& [index, v] : e.risk) {
    const auto it = risk.find(index);
    ASSERT_NE(it, risk.end()) << "risk block " << index;
    EXPECT_LE(std::abs(int{it->second} - int{v}), 1) << "risk block " << index;
  }
}

std::int32_t block_of(const nlohmann::json& d, const char* layer) {
  return d["layers"][layer]["block"].get<std::int32_t>();
}

TEST(HtmlPage, LayersMatchTheRulesOnRandomGrids) {
  std::mt19937 rng(20);
  for (int trial = 0; trial < 12; ++trial) {
    GridGeometry geo;
    geo.size_x = 9 + trial % 4;
    geo.size_y = 8 + trial % 3;
    geo.size_z = trial % 3 == 0 ? 1 : 5 + trial % 2;
    const OccupancyGrid g = random_grid(geo, rng, 0.2 + 0.03 * (trial % 3), 0.25);
    dsp::io::HtmlOptions o;
    o.params.risk_radius_cells = 1 + trial % 3;
    o.params.risk_formula = trial % 2 == 0 ? dsp::RiskFormula::released : dsp::RiskFormula::paper;
    // Every other trial, caps that force merged blocks.
    if (trial % 2 == 1)
      o.max_occupied_cubes = o.max_risk_cubes = o.max_unknown_cubes = 12;
    SCOPED_TRACE("trial " + std::to_string(trial));
    const std::string file = temp_file("layers.html");
    const dsp::io::Result<dsp::io::HtmlSummary> s = dsp::io::write_html(file, g, {}, {}, o);
    ASSERT_TRUE(s) << s.error();
    const nlohmann::json d = page_data(file);
    std::filesystem::remove(file);
    const std::int32_t bo = block_of(d, "occupied"), br = block_of(d, "risk"),
                       bu = block_of(d, "unknown");
    Blocks occupied, risk, unknown;
    apply(occupied, d["stages"][0]["occupied"]);
    apply(risk, d["stages"][0]["risk"]);
    apply(unknown, d["stages"][0]["unknown"]);
    expect_layers(expected(g, o.params, bo, br, bu), occupied, risk, unknown);
    EXPECT_EQ(s.value().occupied.cubes, occupied.size());
    EXPECT_EQ(s.value().risk.cubes, risk.size());
    EXPECT_EQ(s.value().unknown.cubes, unknown.size());
    // Each block size is the smallest whose count fits the cap.
    const Expected half =
        expected(g, o.params, std::max(1, bo / 2), std::max(1, br / 2), std::max(1, bu / 2));
    if (bo > 1) {
      EXPECT_GT(half.occupied.size(), o.max_occupied_cubes);
    }
    if (br > 1) {
      EXPECT_GT(half.risk.size(), o.max_risk_cubes);
    }
    if (bu > 1) {
      EXPECT_GT(half.unknown.size(), o.max_unknown_cubes);
    }
    if (trial % 2 == 0) {
      EXPECT_EQ(bo + br + bu, 3) << "no cap was reached";
    }
  }
}

TEST(HtmlPage, StagesReplayToEachStagesMap) {
  std::mt19937 rng(7);
  for (const std::int32_t size_z : {1, 6}) {
    GridGeometry geo;
    geo.size_x = 14;
    geo.size_y = 11;
    geo.size_z = size_z;
    OccupancyGrid g = random_grid(geo, rng, 0.15, 0.2);
    std::vector<dsp::io::HtmlStage> stages = {{"the map", {}}};
    std::uniform_int_distribution<std::int32_t> x(0, geo.size_x - 1), y(0, geo.size_y - 1),
        z(0, geo.size_z - 1), state(0, 2);
    for (int k = 1; k <= 5; ++k) {
      dsp::io::HtmlStage s{"batch " + std::to_string(k), {}};
      for (int n = 0; n < 3 + 4 * k; ++n)
        s.changes.push_back({Cell{x(rng), y(rng), z(rng)}, static_cast<CellState>(state(rng))});
      stages.push_back(std::move(s));
    }
    dsp::io::HtmlOptions o;
    o.max_occupied_cubes = size_z == 1 ? 1'000 : 60;  // 3D: merged blocks at every stage
    const std::string file = temp_file("stages.html");
    const dsp::io::Result<dsp::io::HtmlSummary> s = dsp::io::write_html(file, g, stages, {}, o);
    ASSERT_TRUE(s) << s.error();
    EXPECT_EQ(s.value().stages, stages.size());
    EXPECT_EQ(s.value().initial_stage, 5);
    const nlohmann::json d = page_data(file);
    std::filesystem::remove(file);
    const std::int32_t bo = block_of(d, "occupied"), br = block_of(d, "risk"),
                       bu = block_of(d, "unknown");
    if (size_z > 1) {
      EXPECT_GT(bo, 1);
    }
    Blocks occupied, risk, unknown;
    for (std::size_t k = 0; k < stages.size(); ++k) {
      SCOPED_TRACE("z " + std::to_string(size_z) + ", stage " + std::to_string(k));
      for (const dsp::CellUpdate& u : stages[k].changes)
        g.set(u.cell, u.state);
      apply(occupied, d["stages"][k]["occupied"]);
      apply(risk, d["stages"][k]["risk"]);
      apply(unknown, d["stages"][k]["unknown"]);
      expect_layers(expected(g, o.params, bo, br, bu), occupied, risk, unknown);
      // The changed cells: each once, with its last state.
      Blocks changed;
      apply(changed, d["stages"][k]["changed"]);
      std::map<std::uint32_t, std::uint8_t> want;
      for (const dsp::CellUpdate& u : stages[k].changes)
        want[static_cast<std::uint32_t>(geo.index(u.cell))] =
            static_cast<std::uint8_t>(static_cast<int>(u.state) + 1);
      EXPECT_EQ(changed, want);
    }
  }
}

/// The cells within `cells` of an occupied cell of g that are not occupied (stamped here).
OccupancyGrid zone_by_hand(const OccupancyGrid& g, double cells) {
  const GridGeometry& geo = g.geometry();
  OccupancyGrid zone(geo, CellState::free);
  const auto r = static_cast<std::int32_t>(cells);
  const std::int32_t rz = geo.is_2d() ? 0 : r;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Cell o = geo.cell(i);
    if (g.at(o) != CellState::occupied)
      continue;
    for (std::int32_t dz = -rz; dz <= rz; ++dz)
      for (std::int32_t dy = -r; dy <= r; ++dy)
        for (std::int32_t dx = -r; dx <= r; ++dx) {
          const Cell v{o.x + dx, o.y + dy, o.z + dz};
          if (geo.contains(v) && dx * dx + dy * dy + dz * dz <= cells * cells &&
              g.at(v) != CellState::occupied)
            zone.set(v, CellState::occupied);
        }
  }
  return zone;
}

TEST(HtmlPage, RobotRadiusIsALayerOfItsOwnAtEveryStage) {
  std::mt19937 rng(11);
  for (const std::int32_t size_z : {1, 6}) {
    GridGeometry geo;
    geo.size_x = 16;
    geo.size_y = 12;
    geo.size_z = size_z;
    geo.resolution_m = 0.5;
    OccupancyGrid g = random_grid(geo, rng, 0.04, 0.2);
    std::vector<dsp::io::HtmlStage> stages = {{"the map", {}}};
    std::uniform_int_distribution<std::int32_t> x(0, geo.size_x - 1), y(0, geo.size_y - 1),
        z(0, geo.size_z - 1), state(0, 2);
    for (int k = 1; k <= 3; ++k) {
      dsp::io::HtmlStage st{"batch " + std::to_string(k), {}};
      for (int n = 0; n < 4; ++n)
        st.changes.push_back({Cell{x(rng), y(rng), z(rng)}, static_cast<CellState>(state(rng))});
      stages.push_back(std::move(st));
    }
    dsp::io::HtmlOptions o;
    o.params.risk_radius_cells = 1;
    o.params.robot_radius_m = 1.0;  // 2 cells
    o.max_occupied_cubes = o.max_risk_cubes = o.max_unknown_cubes = o.max_blocked_cubes =
        1'000'000;  // one cube per cell
    const std::string file = temp_file("radius.html");
    const dsp::io::Result<dsp::io::HtmlSummary> s = dsp::io::write_html(file, g, stages, {}, o);
    ASSERT_TRUE(s) << s.error();
    const nlohmann::json d = page_data(file);
    {
      std::ifstream in(file);
      const std::string page{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
      EXPECT_NE(page.find("id=\"dsp-toggle-blocked\""), std::string::npos);
    }
    std::filesystem::remove(file);
    EXPECT_TRUE(d["params"]["blocked"].get<bool>());
    EXPECT_EQ(d["params"]["robot_radius_m"].get<double>(), 1.0);
    EXPECT_EQ(block_of(d, "blocked"), 1);
    Blocks blocked, risk;
    for (std::size_t k = 0; k < stages.size(); ++k) {
      SCOPED_TRACE("z " + std::to_string(size_z) + ", stage " + std::to_string(k));
      for (const dsp::CellUpdate& u : stages[k].changes)
        g.set(u.cell, u.state);
      apply(blocked, d["stages"][k]["blocked"]);
      apply(risk, d["stages"][k]["risk"]);
      // The zone's cells (3D: those with a face not against another zone cell), by hand.
      const OccupancyGrid zone = zone_by_hand(g, 2.0);
      Blocks want;
      for (std::size_t i = 0; i < zone.size(); ++i) {
        const Cell c = geo.cell(i);
        if (zone.at(c) != CellState::occupied)
          continue;
        bool seen = size_z == 1;
        static constexpr std::int32_t kFaces[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                                      {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
        for (const auto& f : kFaces) {
          const Cell n{c.x + f[0], c.y + f[1], c.z + f[2]};
          seen = seen || !geo.contains(n) || zone.at(n) != CellState::occupied;
        }
        if (seen)
          want[static_cast<std::uint32_t>(i)] = 1;
      }
      EXPECT_EQ(blocked, want);
      // The risk is that of the map with its zone occupied.
      OccupancyGrid body = g;
      for (std::size_t i = 0; i < zone.size(); ++i) {
        if (zone.at(geo.cell(i)) == CellState::occupied)
          body.set(geo.cell(i), CellState::occupied);
      }
      const Expected e = expected(body, o.params, 1, 1, 1);
      ASSERT_EQ(risk.size(), e.risk.size());
      for (const auto& [index, v] : e.risk) {
        const auto it = risk.find(index);
        ASSERT_NE(it, risk.end()) << "risk block " << index;
        EXPECT_LE(std::abs(int{it->second} - int{v}), 1);
      }
      if (k + 1 == stages.size()) {
        EXPECT_EQ(s.value().blocked.cubes, blocked.size());
      }
    }
    EXPECT_FALSE(blocked.empty());
  }
}

TEST(HtmlPage, PathsAreFloat32CellUnits) {
  GridGeometry geo;
  geo.size_x = 6;
  geo.size_y = 5;
  const OccupancyGrid g(geo, CellState::free);
  dsp::io::HtmlPath p;
  p.cells = {{0, 0, 0}, {1, 1, 0}, {2, 1, 0}};
  p.cost = 3.0;
  dsp::io::HtmlPath failed;
  failed.cells = {{0, 0, 0}, {5, 4, 0}};
  failed.status = "no_path";
  dsp::io::HtmlPath smoothed;
  smoothed.kind = dsp::io::HtmlPathKind::smoothed;
  smoothed.line = {{0.5, 0.5, 0.5}, {2.5, 1.5, 0.5}};
  const std::string file = temp_file("paths.html");
  const auto s = dsp::io::write_html(file, g, {}, {p, failed, smoothed}, {});
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s.value().paths, 2u) << "a failed plan is drawn as its markers only";
  const nlohmann::json d = page_data(file);
  std::filesystem::remove(file);
  ASSERT_EQ(d["paths"].size(), 3u);
  const std::vector<std::uint8_t> raw = unbase64(d["paths"][0]["points"]);
  ASSERT_EQ(raw.size(), 3u * 3u * 4u);
  std::vector<float> xyz(9);
  std::memcpy(xyz.data(), raw.data(), raw.size());
  EXPECT_EQ(xyz, (std::vector<float>{0.5f, 0.5f, 0.5f, 1.5f, 1.5f, 0.5f, 2.5f, 1.5f, 0.5f}));
  EXPECT_EQ(d["paths"][0]["cost"], 3.0);
  EXPECT_TRUE(d["paths"][0]["length_m"].is_null());
  EXPECT_EQ(d["paths"][1]["status"], "no_path");
  EXPECT_EQ(d["paths"][2]["kind"], "smoothed");
}

TEST(HtmlPage, PageIsSelfContained) {
  GridGeometry geo;
  geo.size_x = 4;
  geo.size_y = 4;
  const OccupancyGrid g(geo, CellState::free);
  dsp::io::HtmlOptions o;
  o.title = "a </script> <b>title</b>";
  const std::string file = temp_file("page.html");
  const auto s = dsp::io::write_html(file, g, {}, {}, o);
  ASSERT_TRUE(s) << s.error();
  std::ifstream in(file, std::ios::binary);
  const std::string page{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::filesystem::remove(file);
  EXPECT_EQ(page.size(), s.value().bytes);
  EXPECT_NE(page.find("default-src 'none'"), std::string::npos) << "the page may load nothing";
  EXPECT_EQ(page.find("<script src"), std::string::npos);
  EXPECT_EQ(page.find("<link"), std::string::npos);
  EXPECT_NE(page.find("three.js r159"), std::string::npos) << "three.js and its licence line";
  EXPECT_NE(page.find("dspReady"), std::string::npos) << "the viewer";
  // The title cannot end a script element or add markup.
  EXPECT_EQ(page.find("a </script>"), std::string::npos);
  EXPECT_NE(page.find("<title>dsp: a &lt;/script&gt; &lt;b&gt;title&lt;/b&gt;</title>"),
            std::string::npos);
}

TEST(HtmlPage, BadInputIsAnError) {
  GridGeometry geo;
  geo.size_x = 4;
  geo.size_y = 4;
  const OccupancyGrid g(geo, CellState::free);
  const std::string file = temp_file("bad.html");
  dsp::io::HtmlPath outside;
  outside.cells = {{0, 0, 0}, {4, 0, 0}};
  auto s = dsp::io::write_html(file, g, {}, {outside}, {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("cell (4,0) is outside the grid"), std::string::npos) << s.error();
  s = dsp::io::write_html(file, g, {{"a", {}}, {"b", {{Cell{0, 9, 0}, CellState::free}}}}, {}, {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("stage 1: cell (0,9)"), std::string::npos) << s.error();
  dsp::io::HtmlPath track;
  track.kind = dsp::io::HtmlPathKind::track;
  track.cells = {{0, 0, 0}};
  track.points_at_stage = {1, 1};
  s = dsp::io::write_html(file, g, {}, {track}, {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("one entry per stage"), std::string::npos) << s.error();
  EXPECT_FALSE(std::filesystem::exists(file));
  s = dsp::io::write_html("/nonexistent-dir/x.html", g, {}, {}, {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("/nonexistent-dir/x.html: cannot open for writing"), std::string::npos)
      << s.error();
}

}  // namespace
