// write_html: the page's data (layers, stages, paths) and the page itself; the contract is in
// dsp/io/html.hpp, the viewer in src/io/html/viewer.js.
#include "dsp/io/html.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dsp/io/render.hpp"
#include "html_assets.hpp"
#include "html_layers.hpp"
#include "text_util.hpp"

namespace dsp::io {
namespace {

using Json = nlohmann::ordered_json;
using detail::BlockChange;
using detail::BlockLayer;
using detail::LayerKind;

/// The page's layers: a BlockLayer rule over one of a stage's grids. The robot radius's blocked
/// zone is the occupied rule over the grid of the zone's cells (clearance_zone), and the risk
/// layer reads the map with the zone occupied (blocked_grid), which is the map itself without a
/// radius.
enum class Source { map, body, zone };
struct PageLayer {
  const char* name;
  LayerKind kind;
  Source source;
};
constexpr std::array<PageLayer, 4> kPageLayers = {{{"occupied", LayerKind::occupied, Source::map},
                                                   {"risk", LayerKind::risk, Source::body},
                                                   {"unknown", LayerKind::unknown, Source::map},
                                                   {"blocked", LayerKind::occupied, Source::zone}}};

/// A stage's map with the robot radius's blocked zone occupied (`body`) and the zone alone.
struct Clearance {
  OccupancyGrid body, zone;
};

/// The blocked zone's reach in cells along an axis (floor(sqrt(robot_radius_d2))).
std::int32_t clearance_reach(const CostParams& p, const GridGeometry& g) {
  const std::int32_t d2 = robot_radius_d2(p.robot_radius_m, g);
  std::int32_t r = 0;
  while ((r + 1) * (r + 1) <= d2)
    ++r;
  return r;
}

Clearance clearance_of(const OccupancyGrid& m, double radius_m) {
  return Clearance{blocked_grid(m, radius_m), clearance_zone(m, radius_m)};
}

/// `c` brought up to date with `m` after changes in the box [lo, hi): the cells within the reach
/// of it, from a crop of m reaching twice as far (a cell's zone depends on the cells within the
/// reach of it). Work in proportion to the box.
void refresh_clearance(const OccupancyGrid& m, const CostParams& p, std::int32_t reach,
                       const Cell& lo, const Cell& hi, Clearance& c) {
  const GridGeometry& g = m.geometry();
  const std::int32_t rz = g.is_2d() ? 0 : reach;
  const auto grown = [&](std::int32_t by, std::int32_t bz, Cell& a, Cell& b) {
    a = Cell{std::max(0, lo.x - by), std::max(0, lo.y - by), std::max(0, lo.z - bz)};
    b = Cell{std::min(g.size_x, hi.x + by), std::min(g.size_y, hi.y + by),
             std::min(g.size_z, hi.z + bz)};
  };
  Cell ilo, ihi, olo, ohi;
  grown(reach, rz, ilo, ihi);
  grown(2 * reach, 2 * rz, olo, ohi);
  GridGeometry cg = g;
  cg.size_x = ohi.x - olo.x;
  cg.size_y = ohi.y - olo.y;
  cg.size_z = ohi.z - olo.z;
  OccupancyGrid crop(cg, CellState::free);
  std::vector<CellState> row(static_cast<std::size_t>(cg.size_x));
  for (std::int32_t z = olo.z; z < ohi.z; ++z) {
    for (std::int32_t y = olo.y; y < ohi.y; ++y) {
      m.read_row(olo.x, y, z, cg.size_x, row.data());
      for (std::int32_t x = 0; x < cg.size_x; ++x)
        crop.set(Cell{x, y - olo.y, z - olo.z}, row[static_cast<std::size_t>(x)]);
    }
  }
  const OccupancyGrid zone = clearance_zone(crop, p.robot_radius_m);
  for (std::int32_t z = ilo.z; z < ihi.z; ++z) {
    for (std::int32_t y = ilo.y; y < ihi.y; ++y) {
      for (std::int32_t x = ilo.x; x < ihi.x; ++x) {
        const Cell cell{x, y, z};
        const bool in_zone = zone.at(Cell{x - olo.x, y - olo.y, z - olo.z}) == CellState::occupied;
        c.zone.set(cell, in_zone ? CellState::occupied : CellState::free);
        c.body.set(cell, in_zone ? CellState::occupied : m.at(cell));
      }
    }
  }
}

std::string base64(const std::string& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto a = static_cast<unsigned char>(bytes[i]);
    const auto b = static_cast<unsigned char>(bytes[i + 1]);
    const auto c = static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[a >> 2];
    out += kAlphabet[((a & 3) << 4) | (b >> 4)];
    out += kAlphabet[((b & 15) << 2) | (c >> 6)];
    out += kAlphabet[c & 63];
  }
  if (i + 1 == bytes.size()) {
    const auto a = static_cast<unsigned char>(bytes[i]);
    out += kAlphabet[a >> 2];
    out += kAlphabet[(a & 3) << 4];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const auto a = static_cast<unsigned char>(bytes[i]);
    const auto b = static_cast<unsigned char>(bytes[i + 1]);
    out += kAlphabet[a >> 2];
    out += kAlphabet[((a & 3) << 4) | (b >> 4)];
    out += kAlphabet[(b & 15) << 2];
    out += '=';
  }
  return out;
}

/// Increasing indices as LEB128 varints of their differences (the first from 0), and the values.
Json encode_changes(const std::vector<BlockChange>& changes) {
  std::string idx;
  std::string val;
  idx.reserve(changes.size() * 2);
  val.reserve(changes.size());
  std::uint64_t previous = 0;
  for (const auto& [index, value] : changes) {
    std::uint64_t delta = index - previous;
    previous = index;
    while (delta >= 0x80) {
      idx += static_cast<char>((delta & 0x7f) | 0x80);
      delta >>= 7;
    }
    idx += static_cast<char>(delta);
    val += static_cast<char>(value);
  }
  return Json{{"n", changes.size()}, {"idx", base64(idx)}, {"val", base64(val)}};
}

std::string float32_bytes(const std::vector<GridPoint>& points) {
  std::string out;
  out.reserve(points.size() * 12);
  for (const GridPoint& p : points) {
    for (const double v : {p.x, p.y, p.z}) {
      const auto f = static_cast<float>(v);
      char b[4];
      std::memcpy(b, &f, 4);  // little-endian hosts only (static_assert below)
      out.append(b, 4);
    }
  }
  return out;
}
static_assert(std::endian::native == std::endian::little, "the page's arrays are little-endian");

std::string hex(const Rgb& c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
  return buf;
}

Json number_or_null(double v) {
  return std::isfinite(v) ? Json(v) : Json(nullptr);
}

std::string with_commas(std::size_t n) {
  const std::string digits = std::to_string(n);
  std::string s;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0)
      s += ',';
    s += digits[i];
  }
  return s;
}

std::string escape_html(std::string_view s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string cell_text(const Cell& c, bool three_d) {
  std::string s = "(" + std::to_string(c.x) + "," + std::to_string(c.y);
  if (three_d)
    s += "," + std::to_string(c.z);
  return s + ")";
}

/// The bounding box [lo, hi) of the changes; false when there are none.
bool bounds(const std::vector<CellUpdate>& changes, Cell& lo, Cell& hi) {
  if (changes.empty())
    return false;
  lo = hi = changes.front().cell;
  for (const CellUpdate& u : changes) {
    lo = Cell{std::min(lo.x, u.cell.x), std::min(lo.y, u.cell.y), std::min(lo.z, u.cell.z)};
    hi = Cell{std::max(hi.x, u.cell.x), std::max(hi.y, u.cell.y), std::max(hi.z, u.cell.z)};
  }
  hi = Cell{hi.x + 1, hi.y + 1, hi.z + 1};
  return true;
}

std::size_t cap_of(const PageLayer& l, const HtmlOptions& o) {
  if (l.source == Source::zone)
    return o.max_blocked_cubes;
  switch (l.kind) {
    case LayerKind::occupied:
      return o.max_occupied_cubes;
    case LayerKind::risk:
      return o.max_risk_cubes;
    case LayerKind::unknown:
      return o.max_unknown_cubes;
  }
  return 0;
}

/// What a layer's line in the page says about the cells it stands for.
std::string layer_note(const PageLayer& l, bool three_d, std::size_t full, const BlockLayer& layer,
                       std::size_t cap) {
  std::string what;
  switch (l.kind) {
    case LayerKind::occupied:
      what = three_d ? "occupied cells on the surface (a face not against another occupied cell)"
                     : "occupied cells";
      break;
    case LayerKind::risk:
      what = "free cells with risk";
      break;
    case LayerKind::unknown:
      what = three_d ? "unknown cells next to free space" : "unknown cells";
      break;
  }
  if (l.source == Source::zone) {
    what = three_d ? "cells blocked by the robot radius on the zone's surface"
                   : "cells blocked by the robot radius (not occupied)";
  }
  std::string s = with_commas(full) + " " + what;
  if (layer.block() > 1) {
    const std::string b = std::to_string(layer.block());
    s += "; merged into " + b + (three_d ? " x " + b + " x " + b : " x " + b) +
         "-cell blocks to stay under " + with_commas(cap) +
         " cubes: " + with_commas(layer.count()) + " cubes";
  }
  return s;
}

std::string check_inputs(const GridGeometry& g, const std::vector<HtmlStage>& stages,
                         const std::vector<HtmlPath>& paths, std::size_t stage_count) {
  const bool three_d = !g.is_2d();
  for (std::size_t k = 0; k < stages.size(); ++k) {
    for (const CellUpdate& u : stages[k].changes) {
      if (!g.contains(u.cell)) {
        return "stage " + std::to_string(k) + ": cell " + cell_text(u.cell, three_d) +
               " is outside the grid";
      }
    }
  }
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const HtmlPath& p = paths[i];
    const std::string who =
        "path " + std::to_string(i) + (p.label.empty() ? "" : " (" + p.label + ")");
    for (const Cell& c : p.cells) {
      if (!g.contains(c))
        return who + ": cell " + cell_text(c, three_d) + " is outside the grid";
    }
    for (const GridPoint& v : p.line) {
      if (!(v.x >= 0.0 && v.y >= 0.0 && v.z >= 0.0 && v.x <= g.size_x && v.y <= g.size_y &&
            v.z <= g.size_z))
        return who + ": a smoothed vertex lies outside the grid";
    }
    if (!p.points_at_stage.empty() && p.points_at_stage.size() != stage_count)
      return who + ": points_at_stage needs one entry per stage";
    if (p.stage >= static_cast<std::int64_t>(stage_count))
      return who + ": stage " + std::to_string(p.stage) + " does not exist";
  }
  return {};
}

/// The changed cells of a stage, each once (the last change wins), in index order, every k-th
/// above `cap`.
Json changed_cells(const GridGeometry& g, const std::vector<CellUpdate>& changes, std::size_t cap,
                   std::size_t& total) {
  std::map<std::uint64_t, CellState> last;
  for (const CellUpdate& u : changes)
    last[static_cast<std::uint64_t>(g.index(u.cell))] = u.state;
  total = last.size();
  const std::size_t step = cap == 0 ? total + 1 : (total + cap - 1) / std::max<std::size_t>(cap, 1);
  std::vector<BlockChange> kept;
  std::size_t i = 0;
  for (const auto& [index, state] : last) {
    if (step <= 1 || i % step == 0)
      kept.emplace_back(index, static_cast<std::uint8_t>(static_cast<int>(state) + 1));
    ++i;
  }
  Json j = encode_changes(kept);
  j["total"] = total;
  return j;
}

}  // namespace

const char* to_string(HtmlPathKind k) {
  switch (k) {
    case HtmlPathKind::plan:
      return "plan";
    case HtmlPathKind::smoothed:
      return "smoothed";
    case HtmlPathKind::track:
      return "track";
  }
  return "?";
}

Result<HtmlSummary> write_html(const std::string& path, const OccupancyGrid& map,
                               const std::vector<HtmlStage>& stages_in,
                               const std::vector<HtmlPath>& paths, const HtmlOptions& o) {
  using R = Result<HtmlSummary>;
  const GridGeometry& g = map.geometry();
  if (map.size() == 0 || !g.valid())
    return R::failure(detail::file_error(path, "the grid has no cells"));
  const bool risk_on = o.draw_risk && o.params.risk_radius_cells > 0;
  // The robot radius's blocked zone: a layer of its own, and the risk measured from it.
  const bool blocked_on = robot_radius_d2(o.params.robot_radius_m, map.geometry()) > 0;
  if (o.draw_risk && o.params.validate() != Status::ok)
    return R::failure(detail::file_error(path, "invalid cost parameters for the risk layer"));
  std::vector<HtmlStage> default_stage;
  if (stages_in.empty())
    default_stage.push_back(HtmlStage{"map", {}});
  const std::vector<HtmlStage>& stages = stages_in.empty() ? default_stage : stages_in;
  if (std::string why = check_inputs(g, stages, paths, stages.size()); !why.empty())
    return R::failure(detail::file_error(path, why));
  const bool three_d = !g.is_2d();
  const auto last_stage = static_cast<std::int32_t>(stages.size() - 1);
  const std::int32_t shown =
      o.initial_stage < 0 ? last_stage : std::min(o.initial_stage, last_stage);

  HtmlSummary summary;
  summary.stages = stages.size();
  summary.initial_stage = shown;
  std::string page;
  try {
    // The map of stage 0, and of the last stage: each layer's block size fits both under its
    // cap, so it stays the same across the stages. The map itself when there is one stage
    // without changes: no copy of a grid that may be the planner's whole map.
    std::optional<OccupancyGrid> work_copy;
    if (stages.size() > 1 || !stages.front().changes.empty()) {
      work_copy = map;
      for (const CellUpdate& u : stages.front().changes)
        work_copy->set(u.cell, u.state);
    }
    const OccupancyGrid& first_map = work_copy ? *work_copy : map;
    std::optional<OccupancyGrid> last;
    if (stages.size() > 1) {
      last = first_map;
      for (std::size_t k = 1; k < stages.size(); ++k) {
        for (const CellUpdate& u : stages[k].changes)
          last->set(u.cell, u.state);
      }
    }
    // With a robot radius, the body and the zone of the first and the last stage's maps.
    std::optional<Clearance> clear_first, clear_last;
    if (blocked_on) {
      clear_first = clearance_of(first_map, o.params.robot_radius_m);
      if (last)
        clear_last = clearance_of(*last, o.params.robot_radius_m);
    }
    // Without a radius the blocked layer stays empty: a layer over one free cell (its dims are
    // never read, as it draws nothing), so that it costs nothing on a large map.
    GridGeometry one_cell = g;
    one_cell.size_x = one_cell.size_y = one_cell.size_z = 1;
    const OccupancyGrid no_zone(one_cell, CellState::free);
    const auto grid_of = [&](Source src, const OccupancyGrid& m,
                             const std::optional<Clearance>& c) -> const OccupancyGrid& {
      if (src == Source::zone)
        return c ? c->zone : no_zone;
      if (c && src == Source::body)
        return c->body;
      return m;
    };
    const auto layer_on = [&](const PageLayer& l) {
      return l.source == Source::zone ? blocked_on : l.kind != LayerKind::risk || risk_on;
    };
    std::vector<BlockLayer> layers;
    std::vector<std::size_t> full_counts;
    {
      // A pyramid per source grid (the body's with risk, the others' without).
      std::array<std::optional<detail::LayerPyramid>, 3> first_pyramids, last_pyramids;
      const auto pyramid = [&](Source src, bool at_last) -> detail::LayerPyramid& {
        auto& slot = (at_last ? last_pyramids : first_pyramids)[static_cast<std::size_t>(src)];
        if (!slot) {
          const OccupancyGrid& m =
              at_last ? grid_of(src, *last, clear_last) : grid_of(src, first_map, clear_first);
          const bool with_risk = risk_on && (src == Source::body || !blocked_on);
          slot.emplace(m, o.params, with_risk);
        }
        return *slot;
      };
      const std::int32_t longest = std::max({g.size_x, g.size_y, g.size_z});
      for (const PageLayer& pl : kPageLayers) {
        // Without a radius the body is the map: the risk layer reads the map's pyramid.
        const Source src = !blocked_on && pl.source == Source::body ? Source::map : pl.source;
        const std::size_t cap = cap_of(pl, o);
        for (int level = 0;; ++level) {
          const bool drawn = layer_on(pl);
          const std::size_t count =
              drawn ? detail::drawn_count(pl.kind, pyramid(src, false), level) : 0;
          std::size_t most = count;
          if (last && drawn)
            most = std::max(most, detail::drawn_count(pl.kind, pyramid(src, true), level));
          if (level == 0)
            full_counts.push_back(count);
          if (most <= cap || (std::int32_t{1} << level) >= longest || !drawn) {
            layers.emplace_back(pl.kind, pyramid(src, false), level, o.params);
            break;
          }
        }
      }
    }
    last.reset();
    clear_last.reset();
    OccupancyGrid* work = work_copy ? &*work_copy : nullptr;
    const std::int32_t reach = blocked_on ? clearance_reach(o.params, g) : 0;

    // Stage 0: every drawn block; then each stage's changes.
    Json stage_list = Json::array();
    std::array<std::size_t, kPageLayers.size()> counts{};
    for (std::size_t k = 0; k < stages.size(); ++k) {
      Json s;
      s["label"] = stages[k].label;
      std::size_t total = 0;
      s["changed"] = changed_cells(g, stages[k].changes, o.max_changed_cells, total);
      std::array<std::vector<BlockChange>, kPageLayers.size()> changes;
      if (k == 0) {
        for (std::size_t l = 0; l < layers.size(); ++l)
          changes[l] = layers[l].entries();
      } else {
        for (const CellUpdate& u : stages[k].changes)
          work->set(u.cell, u.state);
        Cell lo, hi;
        if (bounds(stages[k].changes, lo, hi)) {
          // Around a changed cell the blocked zone changes as far as the radius reaches.
          Cell glo = lo, ghi = hi;
          if (blocked_on) {
            refresh_clearance(*work, o.params, reach, lo, hi, *clear_first);
            const std::int32_t rz = g.is_2d() ? 0 : reach;
            glo =
                Cell{std::max(0, lo.x - reach), std::max(0, lo.y - reach), std::max(0, lo.z - rz)};
            ghi = Cell{std::min(g.size_x, hi.x + reach), std::min(g.size_y, hi.y + reach),
                       std::min(g.size_z, hi.z + rz)};
          }
          for (std::size_t l = 0; l < layers.size(); ++l) {
            const PageLayer& pl = kPageLayers[l];
            if (!layer_on(pl))
              continue;
            const bool grown = pl.source != Source::map;
            layers[l].update(grid_of(pl.source, *work, clear_first), grown ? glo : lo,
                             grown ? ghi : hi, &changes[l]);
          }
        }
      }
      for (std::size_t l = 0; l < layers.size(); ++l)
        s[kPageLayers[l].name] = encode_changes(changes[l]);
      if (static_cast<std::int32_t>(k) == shown) {
        for (std::size_t l = 0; l < layers.size(); ++l)
          counts[l] = layers[l].count();
      }
      stage_list.push_back(std::move(s));
    }

    Json layer_info = Json::object();
    for (std::size_t l = 0; l < layers.size(); ++l) {
      const BlockLayer& layer = layers[l];
      layer_info[kPageLayers[l].name] = {
          {"block", layer.block()},
          {"dims", {layer.nx(), layer.ny(), layer.nz()}},
          {"note",
           layer_note(kPageLayers[l], three_d, full_counts[l], layer, cap_of(kPageLayers[l], o))},
      };
    }
    summary.occupied = {layers[0].block(), counts[0]};
    summary.risk = {layers[1].block(), counts[1]};
    summary.unknown = {layers[2].block(), counts[2]};
    summary.blocked = {layers[3].block(), counts[3]};

    Json path_list = Json::array();
    for (const HtmlPath& p : paths) {
      std::vector<GridPoint> points = p.line;
      if (points.empty()) {
        points.reserve(p.cells.size());
        for (const Cell& c : p.cells) {
          points.push_back(GridPoint{c.x + 0.5, c.y + 0.5, three_d ? c.z + 0.5 : 0.5});
        }
      } else if (!three_d) {
        for (GridPoint& v : points)
          v.z = 0.5;
      }
      const bool drawn_line = points.size() >= 2 && (p.kind != HtmlPathKind::plan ||
                                                     p.status.empty() || p.status == "ok");
      if (drawn_line && (p.stage < 0 || p.stage == shown) &&
          (p.points_at_stage.empty() || p.points_at_stage[static_cast<std::size_t>(shown)] >= 2))
        ++summary.paths;
      Json j = {
          {"label", p.label},
          {"kind", to_string(p.kind)},
          {"colour", hex(p.colour)},
          {"stage", p.stage},
          {"status", p.status},
          {"cost", number_or_null(p.cost)},
          {"length_m", number_or_null(p.length_m)},
          {"n", points.size()},
          {"points", base64(float32_bytes(points))},
      };
      if (!p.points_at_stage.empty())
        j["at_stage"] = p.points_at_stage;
      path_list.push_back(std::move(j));
    }

    const CostParams& cp = o.params;
    Json data = {
        {"version", 1},
        {"title", o.title},
        {"notes", o.notes},
        {"size", {g.size_x, g.size_y, g.size_z}},
        {"resolution", g.resolution_m},
        {"origin", {g.origin_m.x, g.origin_m.y, g.origin_m.z}},
        {"three_d", three_d},
        {"flip_y", o.flip_y},
        {"params",
         {{"free_cost", cp.free_cost},
          {"unknown_cost", cp.unknown_cost},
          {"risk_radius", cp.risk_radius_cells},
          {"risk_formula", std::string(to_string(cp.risk_formula))},
          {"risk", risk_on},
          {"robot_radius_m", cp.robot_radius_m},
          {"blocked", blocked_on}}},
        {"colours",
         {{"height_low", hex(kHeightLowRgb)},
          {"height_high", hex(kHeightHighRgb)},
          {"occupied_2d", hex(Rgb{40, 40, 40})},
          {"risk_low", hex(kRiskLowRgb)},
          {"risk_mid", hex(kRiskMidRgb)},
          {"risk_high", hex(kRiskHighRgb)},
          {"unknown", hex(kUnknownRgb)},
          {"blocked", hex(kBlockedRgb)},
          {"changed", {hex(Rgb{30, 200, 90}), hex(Rgb{150, 110, 220}), hex(Rgb{230, 30, 30})}}}},
        {"layers", layer_info},
        {"stages", stage_list},
        {"initial_stage", shown},
        {"paths", path_list},
    };
    std::string json = data.dump(-1, ' ', false, Json::error_handler_t::replace);
    // Inside <script>: "</" would end the element.
    for (std::size_t i = 0; (i = json.find("</", i)) != std::string::npos; i += 3)
      json.replace(i, 2, "<\\/");

    page.reserve(json.size() + detail::kThreeJs.size() + detail::kViewerJs.size() + 16384);
    page += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
    page += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
    // Nothing may be loaded from anywhere: everything the page needs is in it.
    page +=
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
        "script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data: blob:\">\n";
    page += "<meta name=\"generator\" content=\"dsp render --html\">\n";
    page += "<title>dsp: " + escape_html(o.title) + "</title>\n<style>\n";
    page += detail::kViewerCss;
    page += "</style>\n</head>\n<body>\n";
    page += detail::kViewerBody;
    page += "<script type=\"application/json\" id=\"dsp-data\">";
    page += json;
    page += "</script>\n";
    // three.js r159 (MIT licence, third_party/three/LICENSE); its build warns on the console
    // that the classic script is deprecated, which is silenced while it loads.
    page += "<script>/* three.js " + std::string(detail::kThreeVersion) +
            ", MIT licence, Copyright 2010-2023 three.js authors */\n"
            "window.dspWarn = console.warn; console.warn = function () {};</script>\n<script>";
    page += detail::kThreeJs;
    page += "</script>\n<script>console.warn = window.dspWarn;</script>\n<script>\n";
    page += detail::kViewerJs;
    page += "</script>\n</body>\n</html>\n";
  } catch (const std::bad_alloc&) {
    return R::failure(detail::file_error(path, "out of memory while building the page"));
  }

  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    const int err = errno;
    return R::failure(
        detail::file_error(path, std::string("cannot open for writing: ") + std::strerror(err)));
  }
  bool ok = std::fwrite(page.data(), 1, page.size(), file) == page.size();
  int err = ok ? 0 : errno;
  if (ok && std::fflush(file) != 0) {
    err = errno;
    ok = false;
  }
  if (std::fclose(file) != 0 && ok) {
    err = errno;
    ok = false;
  }
  if (!ok) {
    std::remove(path.c_str());
    return R::failure(detail::file_error(
        path,
        std::string("cannot write the page: ") + (err != 0 ? std::strerror(err) : "write error")));
  }
  summary.bytes = page.size();
  return summary;
}

}  // namespace dsp::io
