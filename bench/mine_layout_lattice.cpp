// The lattice layout of dsp_mine_gen (bench/mine_layout.hpp).
//
// With the defaults: a 500 m x 500 m x 30 m box; two levels (floors at 2 and 16 m) of 4 m x 4 m
// drifts, each level a random spanning tree plus a few loops over a jittered grid of junctions
// 110 m apart (the same junctions on both levels); shafts between the levels at a few junctions
// (the first one up to the surface, each with a sump below the lower level); short drifts from
// the outer junctions to the box's sides; patches of wall left unseen (holes of unknown cells in
// the shell); and a frontier: past x = frontier_x_m the lower level is not mapped, its drifts end
// open into unknown space.
#include "mine_layout.hpp"

#include <cstdio>
#include <numeric>
#include <optional>

namespace dsp_mine {
namespace {

struct Junction {
  double x = 0, y = 0;
};

class LatticeBuilder {
 public:
  explicit LatticeBuilder(const MineParams& p) : p_(p) { build(); }

  MineLayout take() {
    MineLayout out;
    out.queries = queries();  // (before the primitives move out)
    out.frontier_x = frontier_x_;
    out.cut_top_z = cut_top_z_;
    out.drift_length_m = drift_length_m_;
    out.robot_drift = robot_drift_;
    out.robot_hole = robot_hole_;
    out.summary["junctions"] = {cols_, rows_};
    out.prims = std::move(prims_);
    out.holes = std::move(holes_);
    return out;
  }

 private:
  void build() {
    Rng rng(p_.seed);
    const int levels = static_cast<int>(p_.level_floors_m.size());
    const double w = p_.box_m[0], d = p_.box_m[1];
    cols_ = std::max(
        2, static_cast<int>(std::lround((w - 2 * p_.margin_m) / p_.junction_spacing_m)) + 1);
    rows_ = std::max(
        2, static_cast<int>(std::lround((d - 2 * p_.margin_m) / p_.junction_spacing_m)) + 1);
    const double sx = (w - 2 * p_.margin_m) / (cols_ - 1);
    const double sy = (d - 2 * p_.margin_m) / (rows_ - 1);
    frontier_x_ = p_.frontier_x_m >= 0 ? p_.frontier_x_m : w - p_.margin_m - 0.2 * sx;
    cut_top_z_ = levels > 1
                     ? 0.5 * (p_.level_floors_m[0] + p_.drift_height_m + p_.level_floors_m[1])
                     : p_.box_m[2];

    // The junctions, shared by every level (so that shafts line up).
    std::vector<Junction> grid(static_cast<std::size_t>(cols_ * rows_));
    for (int r = 0; r < rows_; ++r)
      for (int c = 0; c < cols_; ++c)
        grid[static_cast<std::size_t>(r * cols_ + c)] = {
            p_.margin_m + c * sx + rng.uniform(-p_.jitter_m, p_.jitter_m),
            p_.margin_m + r * sy + rng.uniform(-p_.jitter_m, p_.jitter_m)};

    // Each level: a random spanning tree of the grid's edges (Kruskal on shuffled edges) plus a
    // share of the other edges, as loops.
    struct Edge {
      int a, b;
    };
    std::vector<Edge> edges;
    for (int r = 0; r < rows_; ++r)
      for (int c = 0; c < cols_; ++c) {
        if (c + 1 < cols_)
          edges.push_back({r * cols_ + c, r * cols_ + c + 1});
        if (r + 1 < rows_)
          edges.push_back({r * cols_ + c, (r + 1) * cols_ + c});
      }
    nodes_.assign(static_cast<std::size_t>(levels), grid);
    used_.assign(static_cast<std::size_t>(levels), std::vector<bool>(grid.size(), false));
    for (int level = 0; level < levels; ++level) {
      std::vector<Edge> order = edges;
      for (std::size_t i = order.size(); i > 1; --i)
        std::swap(order[i - 1], order[rng.below(i)]);
      std::vector<int> parent(grid.size());
      std::iota(parent.begin(), parent.end(), 0);
      const auto find = [&](int v) {
        while (parent[static_cast<std::size_t>(v)] != v)
          v = parent[static_cast<std::size_t>(v)] =
              parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
        return v;
      };
      const double z0 = p_.level_floors_m[static_cast<std::size_t>(level)];
      for (const Edge& e : order) {
        const int ra = find(e.a), rb = find(e.b);
        const bool tree_edge = ra != rb;
        if (tree_edge)
          parent[static_cast<std::size_t>(ra)] = rb;
        if (!tree_edge && rng.uniform() >= p_.loop_fraction)
          continue;
        const Junction& ja = grid[static_cast<std::size_t>(e.a)];
        const Junction& jb = grid[static_cast<std::size_t>(e.b)];
        add_drift(ja.x, ja.y, jb.x, jb.y, z0, level);
        used_[static_cast<std::size_t>(level)][static_cast<std::size_t>(e.a)] = true;
        used_[static_cast<std::size_t>(level)][static_cast<std::size_t>(e.b)] = true;
      }
      // Drifts from an outer junction to each side of the box (the lower level's east side is
      // past the frontier). The lower level's west drift is where the robot starts.
      for (int side = 0; side < 4; ++side) {  // west, east, south, north
        if (level == 0 && side == 1)
          continue;
        const std::size_t along =
            side < 2 ? static_cast<std::size_t>(rows_) : static_cast<std::size_t>(cols_);
        const int k = static_cast<int>(rng.below(along));
        const int idx = side == 0   ? k * cols_
                        : side == 1 ? k * cols_ + cols_ - 1
                        : side == 2 ? k
                                    : (rows_ - 1) * cols_ + k;
        const Junction& j = grid[static_cast<std::size_t>(idx)];
        const double ex = side == 0 ? 0.0 : side == 1 ? w : j.x;
        const double ey = side == 2 ? 0.0 : side == 3 ? d : j.y;
        if (level == 0 && side == 0)
          robot_drift_ = prims_.size();
        add_drift(j.x, j.y, ex, ey, z0, level);
      }
    }

    // Shafts at junctions left of the frontier: through every level, with a sump; the first one
    // up to the surface (the box's top).
    std::vector<std::size_t> candidates;
    for (std::size_t i = 0; i < grid.size(); ++i)
      if (grid[i].x + p_.shaft_width_m < frontier_x_)
        candidates.push_back(i);
    for (std::size_t i = candidates.size(); i > 1; --i)
      std::swap(candidates[i - 1], candidates[rng.below(i)]);
    const double top = p_.level_floors_m.back() + p_.drift_height_m;
    for (int s = 0; s < p_.shafts && s < static_cast<int>(candidates.size()); ++s) {
      const Junction& j = grid[candidates[static_cast<std::size_t>(s)]];
      Prim q;
      q.kind = Prim::Kind::shaft;
      q.ax = q.bx = j.x;
      q.ay = q.by = j.y;
      q.half_width = 0.5 * p_.shaft_width_m;
      q.z0 = p_.level_floors_m.front() - p_.sump_m;
      q.z1 = s == 0 ? p_.box_m[2] : top;
      q.level = -1;
      prims_.push_back(q);
      for (auto& used : used_)
        used[candidates[static_cast<std::size_t>(s)]] = true;
    }

    // Unseen patches of wall: cubes around points on a drift's side walls, drifts picked by
    // length. One more, deliberately, next to the robot (the update file shows it).
    std::vector<double> cumulative;
    std::vector<std::size_t> drift_ids;
    for (std::size_t i = 0; i < prims_.size(); ++i)
      if (prims_[i].kind == Prim::Kind::drift) {
        drift_length_m_ += prims_[i].length();
        cumulative.push_back(drift_length_m_);
        drift_ids.push_back(i);
      }
    const auto holes = static_cast<int>(std::lround(p_.holes_per_km * drift_length_m_ / 1000.0));
    for (int i = 0; i < holes && !cumulative.empty(); ++i) {
      const double at = rng.uniform() * drift_length_m_;
      const std::size_t which = static_cast<std::size_t>(
          std::lower_bound(cumulative.begin(), cumulative.end(), at) - cumulative.begin());
      const Prim& q = prims_[drift_ids[std::min(which, drift_ids.size() - 1)]];
      const double t = rng.uniform(0.1, 0.9);
      const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
      const double z = q.z0 + rng.uniform(0.25, 0.75) * p_.drift_height_m;
      holes_.push_back(wall_patch(p_, q, t, side, z));
    }
    {
      // The robot's drift runs from its junction (a) west to the side (b): the patch is on its
      // south wall (side +1 of a->b, heading west), 2 m ahead of the robot toward the junction.
      const Prim& q = prims_[robot_drift_];
      const double len = std::max(q.length(), 1e-9);
      const double t = 1.0 - (p_.robot_from_side_m + 2.0) / len;
      robot_hole_ = holes_.size();
      holes_.push_back(
          wall_patch(p_, q, std::clamp(t, 0.0, 1.0), 1.0, q.z0 + 0.5 * p_.drift_height_m));
    }

    // The lower-level drift (mostly along x) across the frontier nearest the box's middle in y.
    for (const Prim& q : prims_)
      if (q.kind == Prim::Kind::drift && q.level == 0 &&
          std::abs(q.bx - q.ax) > std::abs(q.by - q.ay) &&
          std::min(q.ax, q.bx) < frontier_x_ - p_.drift_width_m &&
          std::max(q.ax, q.bx) > frontier_x_ + 1.0) {
        if (!frontier_drift_ || std::abs(q.ay - 0.5 * d) < std::abs(frontier_drift_->ay - 0.5 * d))
          frontier_drift_ = q;
      }
  }

  void add_drift(double ax, double ay, double bx, double by, double z0, int level) {
    Prim q;
    q.kind = Prim::Kind::drift;
    q.ax = ax;
    q.ay = ay;
    q.bx = bx;
    q.by = by;
    q.half_width = 0.5 * p_.drift_width_m;
    q.z0 = z0;
    q.z1 = z0 + p_.drift_height_m;
    q.level = level;
    prims_.push_back(q);
  }

  /// Far-apart junctions on both levels; the robot's start on the lower level's west drift; the
  /// goal in unknown past the frontier.
  [[nodiscard]] std::vector<QuerySpec> queries() const {
    const int levels = static_cast<int>(p_.level_floors_m.size());
    const int lower = 0, upper = levels - 1;
    const auto level_mid_z = [&](int level) {
      return p_.level_floors_m[static_cast<std::size_t>(level)] + 0.5 * p_.drift_height_m;
    };
    const auto nearest_junction = [&](int level, double x, double y, bool known) {
      const auto& js = nodes_[static_cast<std::size_t>(level)];
      double best = 1e300;
      Vec3 at;
      for (std::size_t i = 0; i < js.size(); ++i) {
        if (!used_[static_cast<std::size_t>(level)][i])
          continue;
        if (known && level == lower && js[i].x + p_.drift_width_m >= frontier_x_)
          continue;
        const double dist = std::hypot(js[i].x - x, js[i].y - y);
        if (dist < best) {
          best = dist;
          at = {js[i].x, js[i].y, level_mid_z(level)};
        }
      }
      return at;
    };
    const double W = p_.box_m[0], D = p_.box_m[1];
    const Prim& west = prims_[robot_drift_];
    const Vec3 robot{p_.robot_from_side_m, west.ay, level_mid_z(lower)};
    std::vector<QuerySpec> out;
    out.push_back({"robot (lower level, west drift) to the lower level's far corner", robot,
                   nearest_junction(lower, W, D, true)});
    out.push_back({"upper level, corner to corner", nearest_junction(upper, 0, 0, true),
                   nearest_junction(upper, W, D, true)});
    out.push_back({"lower level to upper level, across the mine",
                   nearest_junction(lower, 0, D, true), nearest_junction(upper, W, 0, true)});
    out.push_back({"upper level to lower level, across the mine",
                   nearest_junction(upper, 0, D * 0.5, true),
                   nearest_junction(lower, W, D * 0.5, true)});
    if (const auto& f = frontier_drift_) {
      // along the crossing drift's centre line (it may be slanted) to x = gx
      const double gx = std::min(frontier_x_ + p_.frontier_goal_m, std::max(f->ax, f->bx));
      const double t = (gx - f->ax) / (f->bx - f->ax);
      out.push_back({"robot to a goal in unknown past the frontier", robot,
                     Vec3{gx, f->ay + t * (f->by - f->ay), level_mid_z(lower)}, true});
    } else {
      std::fprintf(stderr, "dsp_mine_gen: warning: no lower-level drift crosses the frontier\n");
    }
    return out;
  }

  MineParams p_;
  int cols_ = 0, rows_ = 0;
  double frontier_x_ = 0, cut_top_z_ = 0, drift_length_m_ = 0;
  std::vector<Prim> prims_;
  std::vector<Box3> holes_;
  std::vector<std::vector<Junction>> nodes_;
  std::vector<std::vector<bool>> used_;
  std::size_t robot_drift_ = 0, robot_hole_ = 0;
  std::optional<Prim> frontier_drift_;
};

}  // namespace

MineLayout lattice_layout(const MineParams& p) {
  return LatticeBuilder(p).take();
}

}  // namespace dsp_mine
