// The geometry of dsp_mine_gen's synthetic mines (bench/mine_gen.cpp): what a layout produces
// (drifts, ramps and shafts as convex primitives, unseen wall patches and plugs, the frontier, the
// robot's drift, the queries in metres), and the two layouts that produce it:
//
//   lattice    (mine_layout_lattice.cpp): two levels of straight drifts over a jittered grid of
//              junctions, shafts between them.
//   irregular  (mine_layout_irregular.cpp): three levels of winding drifts off a spiral decline,
//              ramps between the levels, branches, cross-cuts, dead ends, plugs of unknown cells
//              across drifts on the routes.
//
// Everything here is in metres, independent of the resolution (but for the few offsets of one cell
// that keep a patch on the wall), so that a mine at 0.4 m and the same mine at 0.1 m differ only in
// their cells. Seeded and deterministic: the same parameters give the same layout (own uniform
// draws on a std::mt19937_64, no implementation-defined distributions). Bench only.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace dsp_mine {

/// What a generated mine looks like. Lengths in metres; the box's minimum corner is the origin.
/// The lattice's fields first; those marked "irregular" only shape the irregular layout.
struct MineParams {
  std::string layout = "lattice";  ///< "lattice" or "irregular"
  std::array<double, 3> box_m{500.0, 500.0, 30.0};
  double resolution_m = 0.4;
  std::uint64_t seed = 1;
  std::vector<double> level_floors_m{2.0, 16.0};  ///< floor height of each level, lowest first
  double drift_width_m = 4.0;
  double drift_height_m = 4.0;
  double junction_spacing_m = 110.0;  ///< the grid of junctions, before jitter
  double margin_m = 30.0;             ///< from the box's sides to the outer junctions
  double jitter_m = 8.0;              ///< junctions move by up to this much in x and y
  double loop_fraction = 0.15;        ///< share of the non-tree edges kept (loops)
  int shafts = 3;
  double shaft_width_m = 4.0;
  double sump_m = 2.0;             ///< shafts reach this far below the lowest floor
  double holes_per_km = 20.0;      ///< unseen wall patches per km of drift
  double hole_size_m = 2.0;        ///< side of a patch (a cube around a point of the wall)
  double frontier_x_m = -1.0;      ///< lower level unmapped past this x; < 0: the layout's default
  double frontier_goal_m = 10.0;   ///< how far past the frontier the goal in unknown lies
  double robot_from_side_m = 5.0;  ///< the robot: on the lower level's west drift, this far in

  double grade = 0.15;             ///< irregular: ramps' and the decline's rise per metre
  double decline_radius_m = 15.0;  ///< irregular: the spiral decline's centre-line radius
  int branches_per_level = 12;     ///< irregular: random walks off the network, each level
  int cross_cuts_per_level = 5;    ///< irregular: short drifts that close loops, each level
  double plugs_per_km = 1.0;       ///< irregular: plugs of unknown cells across random drifts
  double plug_length_m = 1.0;      ///< irregular: a plug's extent along its drift
};

/// Uniform draws of our own: std:: distributions differ between standard libraries.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  std::size_t below(std::size_t n) {
    return static_cast<std::size_t>(uniform() * static_cast<double>(n)) % n;
  }

 private:
  std::mt19937_64 engine_;
};

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

/// A drift: the cells whose centre lies within half the width of the segment a-b (horizontally)
/// and between floor and floor + height. A ramp: a drift whose floor rises linearly by `rise`
/// from a to b (the point's floor is that of its nearest point on the centre line, so that
/// consecutive ramps meet without a step). A shaft: a vertical square prism. All three convex
/// (a ramp's top and bottom are sheared, still convex).
struct Prim {
  enum class Kind { drift, shaft, ramp } kind = Kind::drift;
  double ax = 0, ay = 0, bx = 0, by = 0;  ///< drift, ramp: the centre line; shaft: centre (ax, ay)
  double half_width = 0;
  double z0 = 0, z1 = 0;  ///< [z0, z1): floor and ceiling (a ramp's at a)
  double rise = 0;        ///< ramps: floor at b minus floor at a
  int level = 0;          ///< drifts: their level; ramps: their lower level; shafts: -1

  /// The centre line's parameter nearest (px, py), in [0, 1].
  [[nodiscard]] double nearest_t(double px, double py) const {
    const double dx = bx - ax, dy = by - ay;
    const double len2 = dx * dx + dy * dy;
    const double t = len2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0.0;
    return std::clamp(t, 0.0, 1.0);
  }
  [[nodiscard]] double xy_distance(double px, double py) const {
    const double t = nearest_t(px, py);
    return std::hypot(px - (ax + t * (bx - ax)), py - (ay + t * (by - ay)));
  }
  [[nodiscard]] bool contains(const Vec3& p) const {
    if (kind == Kind::ramp) {
      const double t = nearest_t(p.x, p.y);
      const double floor = z0 + t * rise;
      if (p.z < floor || p.z >= floor + (z1 - z0))
        return false;
      return std::hypot(p.x - (ax + t * (bx - ax)), p.y - (ay + t * (by - ay))) <= half_width;
    }
    if (p.z < z0 || p.z >= z1)
      return false;
    if (kind == Kind::shaft)
      return std::abs(p.x - ax) <= half_width && std::abs(p.y - ay) <= half_width;
    return xy_distance(p.x, p.y) <= half_width;
  }
  /// The floor at the centre line's parameter t (drifts: z0).
  [[nodiscard]] double floor_at(double t) const { return z0 + t * rise; }
  /// Axis-aligned bounds in metres (min, max).
  [[nodiscard]] std::array<Vec3, 2> bounds() const {
    if (kind == Kind::shaft)
      return {Vec3{ax - half_width, ay - half_width, z0},
              Vec3{ax + half_width, ay + half_width, z1}};
    return {Vec3{std::min(ax, bx) - half_width, std::min(ay, by) - half_width,
                 z0 + std::min(0.0, rise)},
            Vec3{std::max(ax, bx) + half_width, std::max(ay, by) + half_width,
                 z1 + std::max(0.0, rise)}};
  }
  [[nodiscard]] double length() const { return std::hypot(bx - ax, by - ay); }
};

struct Box3 {
  Vec3 lo, hi;
  [[nodiscard]] bool contains(const Vec3& p) const {
    return p.x >= lo.x && p.x < hi.x && p.y >= lo.y && p.y < hi.y && p.z >= lo.z && p.z < hi.z;
  }
};

/// A plug of unknown cells across a drift: an upright box turned to the drift's direction (ux, uy)
/// (a unit vector), half_length along it, half_across across it, [z0, z1) in height. Its cells are
/// neither free nor occupied, shell included: the drift's only way on goes through unknown cells.
struct Plug {
  double cx = 0, cy = 0, ux = 1, uy = 0;
  double half_length = 0, half_across = 0;
  double z0 = 0, z1 = 0;

  [[nodiscard]] bool contains(const Vec3& p) const {
    if (p.z < z0 || p.z >= z1)
      return false;
    const double dx = p.x - cx, dy = p.y - cy;
    return std::abs(dx * ux + dy * uy) <= half_length &&
           std::abs(-dx * uy + dy * ux) <= half_across;
  }
  [[nodiscard]] Box3 bounds() const {
    const double ex = std::abs(ux) * half_length + std::abs(uy) * half_across;
    const double ey = std::abs(uy) * half_length + std::abs(ux) * half_across;
    return {{cx - ex, cy - ey, z0}, {cx + ex, cy + ey, z1}};
  }
};

/// One query of the .queries file, in metres; the goal is free, or unknown past the frontier.
struct QuerySpec {
  std::string name;
  Vec3 start_m, goal_m;
  bool goal_unknown = false;
};

/// What a layout produces; mine_gen.cpp turns it into cells, a tree, queries and updates.
struct MineLayout {
  std::vector<Prim> prims;
  std::vector<Box3> holes;  ///< unseen patches of wall (cubes; only their shell cells matter)
  std::vector<Plug> plugs;  ///< unseen plugs across drifts (free and shell cells alike)
  /// The frontier: cells with x >= frontier_x and z < cut_top_z are not mapped.
  double frontier_x = 0, cut_top_z = 0;
  double drift_length_m = 0;  ///< drifts' and ramps' centre lines
  /// The robot's drift: straight along x on the lowest level, from a (inside) to b on the box's
  /// west side; robot_hole: the unseen patch on its south wall 2 m ahead of the robot.
  std::size_t robot_drift = 0, robot_hole = 0;
  std::vector<QuerySpec> queries;
  nlohmann::json summary;  ///< layout-specific parameters and counts, merged into the .json
};

/// The robot's position: on the robot's drift, robot_from_side_m from the west side, mid-height.
inline Vec3 robot_position(const MineParams& p, const MineLayout& layout) {
  const Prim& west = layout.prims[layout.robot_drift];
  return {p.robot_from_side_m, west.ay, p.level_floors_m.front() + 0.5 * p.drift_height_m};
}

/// An unseen patch of wall: a cube of side hole_size_m around the point of q's wall at centre-line
/// parameter t, on `side` (+1: left of a->b), at height z, half a cell outside the drift.
inline Box3 wall_patch(const MineParams& p, const Prim& q, double t, double side, double z) {
  const double dx = q.bx - q.ax, dy = q.by - q.ay, len = std::max(q.length(), 1e-9);
  const double off = 0.5 * p.drift_width_m + 0.5 * p.resolution_m;
  const double cx = q.ax + t * dx - side * dy / len * off;
  const double cy = q.ay + t * dy + side * dx / len * off;
  const double h = 0.5 * p.hole_size_m;
  return Box3{{cx - h, cy - h, z - h}, {cx + h, cy + h, z + h}};
}

MineLayout lattice_layout(const MineParams& p);
MineLayout irregular_layout(const MineParams& p);

}  // namespace dsp_mine
