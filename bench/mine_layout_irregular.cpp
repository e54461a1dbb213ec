// The irregular layout of dsp_mine_gen (bench/mine_layout.hpp): a mine where no
// straight line to the goal follows a tunnel.
//
// With the defaults: a 500 m x 500 m x 30 m box; three levels (floors at 2, 12 and 22 m) of
// 4 m x 4 m drifts; a spiral decline (a ramp winding down at 15%, radius 15 m) joins them, each
// level leaving it through a short access drift. Every other drift is a walk of 4 m steps whose
// curvature drifts at random (turning radius 25 m or more), so that junctions fall anywhere and
// drifts run at every angle:
//
//   - haulage drifts: walks steered from the nearest point of the level's network to targets
//     (the far corners, a portal on one side of the box per level, the top of the ramp from the
//     level below, the robot's adit); a haulage drift that runs into another makes a junction;
//   - ramps: one climbing walk from each level to the next, away from the decline (loops between
//     levels);
//   - a sealed branch on the middle level: a dead end that nothing else joins, cut by two plugs
//     of unknown cells (bench/mine_layout.hpp, Plug): a query's only way to its end goes through
//     both;
//   - branches: free walks off the network that end in a dead end (at their length, the box's
//     margin, or short of another drift) or join the drift they come near (a loop), if the
//     network's way round is long;
//   - cross-cuts: short gently curved drifts between two drifts whose way round is long;
//   - a raise (a shaft) from a sump below the lowest level to the surface;
//   - unseen patches of wall (as the lattice's), plugs across random drifts, and the frontier:
//     past frontier_x the lowest level is not mapped (a haulage drift runs into it).
//
// The robot's drift is a straight adit from the box's west side (so that the updates are the
// lattice's). Mapped cells reach the six sides of the box: adit west, portals south (lowest
// level), east (middle) and north (upper), the raise's top and its sump's bottom.
//
// The network is a graph of the walks' vertices (edges along walks, and where walks meet): its
// distances decide whether a walk closes a loop (the way round must be long), and a spatial hash
// of 16 m cells per level finds the vertices near a point.
#include "mine_layout.hpp"

#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <queue>
#include <unordered_map>

namespace dsp_mine {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kStep = 4.0;                 // metres between a walk's vertices
constexpr double kMaxCurvature = 1.0 / 25.0;  // 1/m: free walks turn no tighter than 25 m
constexpr double kGap = 9.0;                  // centre lines this close: a walk joins or stops
constexpr double kCell = 16.0;                // spatial hash cell, metres
constexpr double kAditLength = 30.0;          // the robot's straight adit from the west side
constexpr double kInf = std::numeric_limits<double>::infinity();

double wrap(double a) {
  while (a > kPi)
    a -= 2 * kPi;
  while (a < -kPi)
    a += 2 * kPi;
  return a;
}

/// What a vertex may take part in. Obstacles (the decline, ramps' middles) and sealed vertices
/// (the sealed branch) are never joined: a walk stops short of them.
enum class Role : std::uint8_t { open, sealed, obstacle };

struct Node {
  double x = 0, y = 0, z = 0;  ///< z: the floor
  int level = 0;               ///< flat vertices: their level; ramps: the lower level
  Role role = Role::open;
};

/// A walk's options.
struct WalkSpec {
  int level = 0;
  double heading = 0;                            ///< radians, of the first step
  std::vector<std::array<double, 2>> waypoints;  ///< steered through in order (haulage)
  std::optional<int> end_node;                   ///< linked after the last waypoint
  double max_length = 0;                         ///< free walks: stop after this many metres
  bool free_walk = true;                         ///< stops at the margin and short of other drifts
  bool may_join = false;  ///< a free walk near another drift: joins it (else stops)
  Role role = Role::open;
};

class IrregularBuilder {
 public:
  explicit IrregularBuilder(const MineParams& p) : p_(p), rng_(p.seed) {
    levels_ = static_cast<int>(p_.level_floors_m.size());
    index_.resize(static_cast<std::size_t>(levels_));
    build();
  }

  MineLayout take() {
    out_.summary["irregular"] = {{"vertices", nodes_.size()},      {"walks", lines_.size()},
                                 {"dead_ends", dead_ends_},        {"joins", joins_},
                                 {"cross_cuts", cross_cuts_},      {"ramps", ramps_},
                                 {"decline_turns", decline_turns_}};
    return std::move(out_);
  }

 private:
  // ------------------------------------------------------------------ the graph

  double floor_of(int level) const { return p_.level_floors_m[static_cast<std::size_t>(level)]; }
  double mid_z(int level) const { return floor_of(level) + 0.5 * p_.drift_height_m; }

  static std::uint64_t hash_key(int cx, int cy) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(cx)) << 32) |
           static_cast<std::uint32_t>(cy);
  }
  void index_at(int id, int level) {
    const Node& n = nodes_[static_cast<std::size_t>(id)];
    index_[static_cast<std::size_t>(level)][hash_key(static_cast<int>(std::floor(n.x / kCell)),
                                                     static_cast<int>(std::floor(n.y / kCell)))]
        .push_back(id);
  }
  /// A vertex, indexed on its level and on the levels in `also`.
  int add_node(double x, double y, double z, int level, Role role,
               std::initializer_list<int> also = {}) {
    nodes_.push_back({x, y, z, level, role});
    adj_.emplace_back();
    const int id = static_cast<int>(nodes_.size()) - 1;
    index_at(id, level);
    for (const int l : also)
      if (l != level && l >= 0 && l < levels_)
        index_at(id, l);
    return id;
  }
  void link(int a, int b) {
    const Node &na = nodes_[static_cast<std::size_t>(a)], &nb = nodes_[static_cast<std::size_t>(b)];
    const double d = std::hypot(std::hypot(na.x - nb.x, na.y - nb.y), na.z - nb.z);
    adj_[static_cast<std::size_t>(a)].push_back({b, d});
    adj_[static_cast<std::size_t>(b)].push_back({a, d});
  }
  /// The nearest vertex indexed on `level` within `radius` of (x, y) that `keep` accepts.
  std::pair<int, double> nearest(int level, double x, double y, double radius,
                                 const std::function<bool(int)>& keep) const {
    const auto& idx = index_[static_cast<std::size_t>(level)];
    int best = -1;
    double best_d = kInf;
    const auto consider = [&](int id) {
      const Node& n = nodes_[static_cast<std::size_t>(id)];
      const double d = std::hypot(n.x - x, n.y - y);
      if (d <= radius && (d < best_d || (d == best_d && id < best)) && keep(id)) {
        best = id;
        best_d = d;
      }
    };
    if (!(radius < 4 * (p_.box_m[0] + p_.box_m[1]))) {  // everywhere: every cell (ties by id)
      for (const auto& [key, ids] : idx)
        for (const int id : ids)
          consider(id);
      return {best, best_d};
    }
    const int cx0 = static_cast<int>(std::floor((x - radius) / kCell));
    const int cx1 = static_cast<int>(std::floor((x + radius) / kCell));
    const int cy0 = static_cast<int>(std::floor((y - radius) / kCell));
    const int cy1 = static_cast<int>(std::floor((y + radius) / kCell));
    for (int cy = cy0; cy <= cy1; ++cy)
      for (int cx = cx0; cx <= cx1; ++cx) {
        const auto it = idx.find(hash_key(cx, cy));
        if (it == idx.end())
          continue;
        for (const int id : it->second)
          consider(id);
      }
    return {best, best_d};
  }
  /// The network's distance from a to b, or kInf past `limit` (Dijkstra, cut off).
  double graph_distance(int a, int b, double limit) const {
    std::unordered_map<int, double> dist{{a, 0.0}};
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    open.push({0.0, a});
    while (!open.empty()) {
      const auto [d, v] = open.top();
      open.pop();
      if (v == b)
        return d;
      if (d > dist[v])
        continue;
      for (const auto& [w, len] : adj_[static_cast<std::size_t>(v)]) {
        const double nd = d + len;
        if (nd > limit)
          continue;
        const auto it = dist.find(w);
        if (it == dist.end() || nd < it->second) {
          dist[w] = nd;
          open.push({nd, w});
        }
      }
    }
    return kInf;
  }
  /// The direction of the network at a vertex (of its first neighbour), radians.
  double direction_at(int id) const {
    const Node& n = nodes_[static_cast<std::size_t>(id)];
    for (const auto& [w, len] : adj_[static_cast<std::size_t>(id)]) {
      const Node& m = nodes_[static_cast<std::size_t>(w)];
      if (std::hypot(m.x - n.x, m.y - n.y) > 1e-6)
        return std::atan2(m.y - n.y, m.x - n.x);
    }
    return 0.0;
  }
  bool inside_margin(double x, double y, double margin) const {
    return x >= margin && y >= margin && x <= p_.box_m[0] - margin && y <= p_.box_m[1] - margin;
  }
  /// An open vertex of `level`, drawn uniformly among those `keep` accepts (-1: none).
  int random_node(int level, const std::function<bool(const Node&)>& keep) {
    std::vector<int> ids;
    for (std::size_t i = 0; i < nodes_.size(); ++i)
      if (nodes_[i].level == level && nodes_[i].role == Role::open &&
          nodes_[i].z == floor_of(level) && keep(nodes_[i]))
        ids.push_back(static_cast<int>(i));
    return ids.empty() ? -1 : ids[rng_.below(ids.size())];
  }

  // ------------------------------------------------------------------ walks

  /// A walk from vertex `from` (flat, on spec.level): its vertices, `from` first. Free walks end
  /// at max_length, at the margin, or near another drift (joined or stopped short); steered walks
  /// at their last waypoint (and end_node).
  std::vector<int> walk(int from, const WalkSpec& spec) {
    std::vector<int> line{from};
    const Node start = nodes_[static_cast<std::size_t>(from)];
    double x = start.x, y = start.y, h = spec.heading, noise = 0, travelled = 0;
    std::size_t wp = 0;
    const double z = floor_of(spec.level);
    int steps_left = 1000;
    if (!spec.waypoints.empty()) {
      double total = 0, px = x, py = y;
      for (const auto& w : spec.waypoints) {
        total += std::hypot(w[0] - px, w[1] - py);
        px = w[0];
        py = w[1];
      }
      steps_left = static_cast<int>(3.0 * total / kStep) + 30;
    }
    const auto own_or_origin = [&](int id) {
      const Node& n = nodes_[static_cast<std::size_t>(id)];
      if (std::hypot(n.x - start.x, n.y - start.y) < 2.0 * kGap)
        return true;
      return std::find(line.begin(), line.end(), id) != line.end();
    };
    while (true) {
      noise = std::clamp(0.8 * noise + rng_.uniform(-1.0, 1.0) * 0.5 * kMaxCurvature,
                         -kMaxCurvature, kMaxCurvature);
      double kappa = noise;
      bool straight = false;
      if (wp < spec.waypoints.size()) {
        const auto& w = spec.waypoints[wp];
        const double err = wrap(std::atan2(w[1] - y, w[0] - x) - h);
        // Circling a waypoint, or too close to turn to it: head straight for it.
        straight =
            --steps_left < 0 || (std::hypot(w[0] - x, w[1] - y) < 24.0 && std::abs(err) > 0.6);
        kappa = straight
                    ? 0.0
                    : std::clamp(0.5 * noise + err / 20.0, -3 * kMaxCurvature, 3 * kMaxCurvature);
        if (straight)
          h = std::atan2(w[1] - y, w[0] - x);
      }
      h = wrap(h + kappa * kStep);
      const double nx = x + kStep * std::cos(h), ny = y + kStep * std::sin(h);
      if (spec.free_walk) {
        if (travelled >= spec.max_length || !inside_margin(nx, ny, 0.5 * p_.margin_m)) {
          ++dead_ends_;
          break;
        }
        const auto [near_id, near_d] =
            nearest(spec.level, nx, ny, kGap, [&](int id) { return !own_or_origin(id); });
        if (near_id >= 0) {
          const Node& m = nodes_[static_cast<std::size_t>(near_id)];
          const bool joinable = spec.may_join && m.role == Role::open && m.z == z &&
                                rng_.uniform() < 0.6 &&
                                graph_distance(line.back(), near_id, 2.0 * near_d + 40.0) == kInf;
          if (joinable) {
            line.push_back(near_id);
            link(line[line.size() - 2], near_id);
            ++joins_;
          } else {
            ++dead_ends_;
          }
          break;
        }
      }
      const int id = add_node(nx, ny, z, spec.level, spec.role);
      link(line.back(), id);
      line.push_back(id);
      if (!spec.free_walk)
        link_crossings(id, line);
      x = nx;
      y = ny;
      travelled += kStep;
      if (wp < spec.waypoints.size()) {
        const auto& w = spec.waypoints[wp];
        const double d = std::hypot(w[0] - x, w[1] - y);
        if (d < 1.5 * kStep || (straight && d < kStep)) {
          if (++wp == spec.waypoints.size()) {
            if (d > 0.5) {  // the last waypoint itself
              const int last = add_node(w[0], w[1], z, spec.level, spec.role);
              link(line.back(), last);
              line.push_back(last);
            }
            break;
          }
          steps_left =
              static_cast<int>(
                  3.0 * std::hypot(spec.waypoints[wp][0] - x, spec.waypoints[wp][1] - y) / kStep) +
              30;
        }
      }
    }
    if (spec.end_node) {
      link(line.back(), *spec.end_node);
      line.push_back(*spec.end_node);
    }
    return line;
  }
  /// Where a steered walk runs through another drift of its level: a junction of the graph.
  void link_crossings(int id, const std::vector<int>& line) {
    const Node n = nodes_[static_cast<std::size_t>(id)];
    const auto [m, d] = nearest(n.level, n.x, n.y, 0.75 * kStep, [&](int other) {
      const Node& o = nodes_[static_cast<std::size_t>(other)];
      return o.role == Role::open && o.z == n.z &&
             std::find(line.begin(), line.end(), other) == line.end();
    });
    if (m >= 0)
      link(id, m);
  }
  /// A steered walk from `from`, or else from the level's vertex nearest the first waypoint.
  std::vector<int> haul(int level, std::vector<std::array<double, 2>> waypoints,
                        std::optional<int> end_node = std::nullopt,
                        std::optional<int> from_node = std::nullopt) {
    const auto& w = waypoints.front();
    const int from =
        from_node ? *from_node : nearest(level, w[0], w[1], kInf, [&](int id) {
                                   const Node& n = nodes_[static_cast<std::size_t>(id)];
                                   return n.role == Role::open && n.z == floor_of(level) &&
                                          n.level == level && !past_frontier(n.x, level);
                                 }).first;
    WalkSpec s;
    s.level = level;
    const Node& f = nodes_[static_cast<std::size_t>(from)];
    s.heading = std::atan2(w[1] - f.y, w[0] - f.x) + rng_.uniform(-0.4, 0.4);
    s.waypoints = std::move(waypoints);
    s.end_node = end_node;
    s.free_walk = false;
    std::vector<int> line = walk(from, s);
    lines_.push_back(line);
    return line;
  }
  bool past_frontier(double x, int level) const { return level == 0 && x >= frontier_x_ - 8.0; }

  // ------------------------------------------------------------------ the mine

  void build() {
    const double W = p_.box_m[0], D = p_.box_m[1], m = p_.margin_m;
    frontier_x_ = p_.frontier_x_m >= 0 ? p_.frontier_x_m : 0.85 * W;
    out_.frontier_x = frontier_x_;
    out_.cut_top_z =
        levels_ > 1 ? 0.5 * (floor_of(0) + p_.drift_height_m + floor_of(1)) : p_.box_m[2];
    decline();
    const int middle = std::min(1, levels_ - 1);
    std::optional<int> ramp_top;  // the top of the ramp from the level below
    for (int level = 0; level < levels_; ++level) {
      // The root: the end of the access drift from the decline (or the adit's, alone).
      if (level == 0)
        adit();
      // The ramp's top and the adit hang from the root, so that the level is one network.
      const int root = roots_[static_cast<std::size_t>(level)];
      if (ramp_top) {
        const Node& t = nodes_[static_cast<std::size_t>(*ramp_top)];
        const double h = ramp_heading_;
        haul(level, {{t.x + 16.0 * std::cos(h), t.y + 16.0 * std::sin(h)}}, *ramp_top, root);
      }
      const auto rx = [&](double lo, double hi) { return rng_.uniform(lo, hi); };
      if (level == 0) {
        const Node& a = nodes_[static_cast<std::size_t>(adit_inner_)];
        haul(0, {{a.x + 16.0, a.y}}, adit_inner_, root);
        const double x = rx(0.45, 0.6) * W;
        haul(0, {{x, m}, {x, 0.0}});  // south portal
        haul(0, {{rx(0.6, 0.75) * W, D - m}});
        haul(0, {{rx(0.15, 0.35) * W, rx(0.15, 0.35) * D}});
        frontier_line_ = haul(0, {{std::min(frontier_x_ + 4.0 * p_.frontier_goal_m, W - 0.5 * m),
                                   rx(0.35, 0.65) * D}});
      } else if (level == middle) {
        haul(level, {{m, D - m}});
        haul(level, {{W - m, m}});
        const double y = rx(0.35, 0.65) * D;
        haul(level, {{W - m, y}, {W, y}});  // east portal
        haul(level, {{rx(0.3, 0.7) * W, rx(0.3, 0.7) * D}});
      } else {
        haul(level, {{W - m, D - m}});
        haul(level, {{m, m}});
        const double x = rx(0.35, 0.65) * W;
        haul(level, {{x, D - m}, {x, D}});  // north portal
        haul(level, {{rx(0.3, 0.7) * W, rx(0.3, 0.7) * D}});
      }
      if (level == middle && levels_ > 1)
        sealed_branch(level);
      for (int b = 0; b < p_.branches_per_level; ++b)
        branch(level);
      for (int c = 0, tries = 0; c < p_.cross_cuts_per_level && tries < 60; ++tries)
        c += cross_cut(level) ? 1 : 0;
      ramp_top.reset();
      if (level + 1 < levels_)
        ramp_top = ramp(level);
    }
    raises();
    to_prims();
    plugs();
    holes();
    queries();
  }

  /// The spiral decline from the top level's floor down to the lowest's; its vertices are
  /// obstacles on every level. access_[level]: where each level's access drift leaves it.
  void decline() {
    const double W = p_.box_m[0], D = p_.box_m[1], r = p_.decline_radius_m;
    centre_ = {rng_.uniform(0.35, 0.5) * W, rng_.uniform(0.4, 0.6) * D};
    double phi = rng_.uniform(0.0, 2 * kPi);
    const double turn = rng_.uniform() < 0.5 ? -1.0 : 1.0;
    access_.assign(static_cast<std::size_t>(levels_), -1);
    const auto at = [&](double a, double z, int level) {
      const int id = add_node(centre_[0] + r * std::cos(a), centre_[1] + r * std::sin(a), z, level,
                              Role::obstacle);
      for (int l = 0; l < levels_; ++l)
        if (l != level)
          index_at(id, l);
      return id;
    };
    int prev = at(phi, floor_of(levels_ - 1), levels_ - 1);
    access_[static_cast<std::size_t>(levels_ - 1)] = prev;
    access_phi_.assign(static_cast<std::size_t>(levels_), phi);
    std::vector<int> line{prev};
    for (int level = levels_ - 1; level > 0; --level) {
      const double dz = floor_of(level) - floor_of(level - 1);
      const double arc = dz / p_.grade;
      const int n = std::max(1, static_cast<int>(std::ceil(arc / (r * kPi / 12.0))));
      for (int s = 1; s <= n; ++s) {
        const int id = at(phi + turn * arc / r * s / n, floor_of(level) - dz * s / n, level - 1);
        link(prev, id);
        line.push_back(id);
        prev = id;
      }
      phi += turn * arc / r;
      decline_turns_ += arc / (2 * kPi * r);
      access_[static_cast<std::size_t>(level - 1)] = prev;
      access_phi_[static_cast<std::size_t>(level - 1)] = phi;
    }
    lines_.push_back(line);
    // Each level's access drift: straight out from the decline, 24 m.
    for (int level = 0; level < levels_; ++level) {
      const double a = access_phi_[static_cast<std::size_t>(level)];
      int last = access_[static_cast<std::size_t>(level)];
      std::vector<int> access{last};
      for (int s = 1; s <= 6; ++s) {
        const double rr = r + kStep * s;
        const int id = add_node(centre_[0] + rr * std::cos(a), centre_[1] + rr * std::sin(a),
                                floor_of(level), level, Role::open);
        link(last, id);
        access.push_back(id);
        last = id;
      }
      roots_.push_back(last);
      lines_.push_back(access);
    }
  }

  /// The robot's adit: straight from (kAditLength, y) to the west side.
  void adit() {
    const double y = rng_.uniform(0.25, 0.75) * p_.box_m[1];
    adit_inner_ = add_node(kAditLength, y, floor_of(0), 0, Role::open);
    const int outer = add_node(0.0, y, floor_of(0), 0, Role::open);
    link(adit_inner_, outer);
    adit_line_ = lines_.size();
    lines_.push_back({adit_inner_, outer});
  }

  /// A dead end on `level` that nothing joins, cut by two plugs: the query behind them.
  void sealed_branch(int level) {
    const double r = p_.decline_radius_m;
    for (int attempt = 0; attempt < 60; ++attempt) {
      const int from = random_node(level, [&](const Node& n) {
        return inside_margin(n.x, n.y, p_.margin_m) &&
               std::hypot(n.x - centre_[0], n.y - centre_[1]) > r + 25.0;
      });
      if (from < 0)
        break;
      WalkSpec s;
      s.level = level;
      const double sign = rng_.uniform() < 0.5 ? -1.0 : 1.0;
      s.heading = direction_at(from) + sign * rng_.uniform(0.3 * kPi, 0.55 * kPi);
      s.max_length = std::min(100.0, 0.5 * std::min(p_.box_m[0], p_.box_m[1]));
      s.role = Role::sealed;
      const std::size_t mark = nodes_.size();
      const int dead = dead_ends_;
      std::vector<int> line = walk(from, s);
      if (static_cast<double>(line.size()) * kStep >= 0.6 * s.max_length && line.back() != from &&
          nodes_[static_cast<std::size_t>(line.back())].role == Role::sealed) {
        lines_.push_back(line);
        sealed_line_ = lines_.size() - 1;
        return;
      }
      unwind(mark, line);
      dead_ends_ = dead;
    }
    std::fprintf(stderr, "dsp_mine_gen: warning: no room for the sealed branch\n");
  }
  /// Forgets the vertices from `mark` on (a walk given up).
  void unwind(std::size_t mark, const std::vector<int>& line) {
    for (auto& idx : index_)
      for (auto& [key, ids] : idx)
        ids.erase(std::remove_if(ids.begin(), ids.end(),
                                 [&](int id) { return static_cast<std::size_t>(id) >= mark; }),
                  ids.end());
    for (const int id : line)
      if (static_cast<std::size_t>(id) < mark) {
        auto& a = adj_[static_cast<std::size_t>(id)];
        a.erase(std::remove_if(
                    a.begin(), a.end(),
                    [&](const auto& e) { return static_cast<std::size_t>(e.first) >= mark; }),
                a.end());
      }
    nodes_.resize(mark);
    adj_.resize(mark);
  }

  /// A free walk off the network: a dead end, or a loop where it comes near another drift.
  void branch(int level) {
    const double r = p_.decline_radius_m;
    const int from = random_node(level, [&](const Node& n) {
      return !past_frontier(n.x, level) && inside_margin(n.x, n.y, p_.margin_m) &&
             std::hypot(n.x - centre_[0], n.y - centre_[1]) > r + 12.0;
    });
    if (from < 0)
      return;
    WalkSpec s;
    s.level = level;
    const double sign = rng_.uniform() < 0.5 ? -1.0 : 1.0;
    s.heading = direction_at(from) + sign * rng_.uniform(0.25 * kPi, 0.6 * kPi);
    s.max_length = rng_.uniform(30.0, 130.0);
    s.may_join = true;
    const std::vector<int> line = walk(from, s);
    if (line.size() > 1)
      lines_.push_back(line);
  }

  /// A short, gently curved drift between two open vertices whose way round is long.
  bool cross_cut(int level) {
    const int a = random_node(level, [&](const Node& n) {
      return !past_frontier(n.x, level) && inside_margin(n.x, n.y, 0.5 * p_.margin_m);
    });
    if (a < 0)
      return false;
    const Node na = nodes_[static_cast<std::size_t>(a)];
    const double lo = 16.0, hi = 60.0;
    const auto [b, d] = nearest(level, na.x, na.y, hi, [&](int id) {
      const Node& n = nodes_[static_cast<std::size_t>(id)];
      return n.role == Role::open && n.z == na.z && !past_frontier(n.x, level) &&
             std::hypot(n.x - na.x, n.y - na.y) >= lo;
    });
    if (b < 0 || graph_distance(a, b, 2.0 * d + 40.0) < kInf)
      return false;
    const Node nb = nodes_[static_cast<std::size_t>(b)];
    // A quadratic Bezier a -> c -> b, c off the chord's middle.
    const double bend = rng_.uniform(-0.25, 0.25) * d;
    const double cx = 0.5 * (na.x + nb.x) - bend * (nb.y - na.y) / d;
    const double cy = 0.5 * (na.y + nb.y) + bend * (nb.x - na.x) / d;
    const int n = std::max(2, static_cast<int>(std::ceil(d / kStep)));
    std::vector<std::array<double, 2>> pts;
    for (int s = 1; s < n; ++s) {
      const double t = static_cast<double>(s) / n, u = 1 - t;
      const double px = u * u * na.x + 2 * u * t * cx + t * t * nb.x;
      const double py = u * u * na.y + 2 * u * t * cy + t * t * nb.y;
      const auto [o, od] = nearest(level, px, py, 0.8 * kGap, [&](int id) {
        const Node& q = nodes_[static_cast<std::size_t>(id)];
        return std::hypot(q.x - na.x, q.y - na.y) > kGap &&
               std::hypot(q.x - nb.x, q.y - nb.y) > kGap;
      });
      if (o >= 0)
        return false;  // through another drift
      pts.push_back({px, py});
    }
    std::vector<int> line{a};
    for (const auto& pt : pts) {
      const int id = add_node(pt[0], pt[1], na.z, level, Role::open);
      link(line.back(), id);
      line.push_back(id);
    }
    link(line.back(), b);
    line.push_back(b);
    lines_.push_back(line);
    ++cross_cuts_;
    return true;
  }

  /// A ramp from `level` up to the next, climbing at the grade: its top vertex (open, on the
  /// level above), or none if no room was found.
  std::optional<int> ramp(int level) {
    const double r = p_.decline_radius_m;
    const double dz = floor_of(level + 1) - floor_of(level);
    const int n = std::max(2, static_cast<int>(std::ceil(dz / p_.grade / kStep)));
    for (int attempt = 0; attempt < 80; ++attempt) {
      const int from = random_node(level, [&](const Node& q) {
        return !past_frontier(q.x + 40.0, level) && inside_margin(q.x, q.y, p_.margin_m) &&
               std::hypot(q.x - centre_[0], q.y - centre_[1]) > r + 25.0;
      });
      if (from < 0)
        break;
      const Node f = nodes_[static_cast<std::size_t>(from)];
      const double sign = rng_.uniform() < 0.5 ? -1.0 : 1.0;
      double h = direction_at(from) + sign * rng_.uniform(0.3 * kPi, 0.6 * kPi);
      double x = f.x, y = f.y, noise = 0;
      std::vector<std::array<double, 3>> pts;
      bool ok = true;
      for (int s = 1; s <= n && ok; ++s) {
        noise = std::clamp(0.8 * noise + rng_.uniform(-1.0, 1.0) * 0.5 * kMaxCurvature,
                           -kMaxCurvature, kMaxCurvature);
        h += noise * kStep;
        x += kStep * std::cos(h);
        y += kStep * std::sin(h);
        const double z = floor_of(level) + dz * s / n;
        ok = inside_margin(x, y, 0.5 * p_.margin_m);
        for (const int l : {level, level + 1}) {
          const auto [o, od] = nearest(l, x, y, kGap, [&](int id) {
            const Node& q = nodes_[static_cast<std::size_t>(id)];
            return std::hypot(q.x - f.x, q.y - f.y) > 2.0 * kGap;
          });
          ok = ok && o < 0;
        }
        pts.push_back({x, y, z});
      }
      if (!ok)
        continue;
      std::vector<int> line{from};
      for (std::size_t s = 0; s < pts.size(); ++s) {
        const bool top = s + 1 == pts.size();
        const int id = add_node(pts[s][0], pts[s][1], pts[s][2], top ? level + 1 : level,
                                top ? Role::open : Role::obstacle, {top ? level : level + 1});
        link(line.back(), id);
        line.push_back(id);
      }
      lines_.push_back(line);
      ramp_heading_ = h;
      ++ramps_;
      return line.back();
    }
    std::fprintf(stderr, "dsp_mine_gen: warning: no room for a ramp from level %d\n", level);
    return std::nullopt;
  }

  /// Raises (shafts) from a sump below the lowest level; the first one to the surface.
  void raises() {
    const double r = p_.decline_radius_m;
    const double top = floor_of(levels_ - 1) + p_.drift_height_m;
    for (int s = 0; s < p_.shafts; ++s) {
      const int at = random_node(0, [&](const Node& n) {
        if (past_frontier(n.x + 10.0, 0) || !inside_margin(n.x, n.y, p_.margin_m) ||
            std::hypot(n.x - centre_[0], n.y - centre_[1]) < r + 20.0)
          return false;
        for (int l = 1; l < levels_; ++l)  // nothing on the levels above but open drifts
          if (nearest(l, n.x, n.y, kGap + 4.0, [&](int id) {
                return nodes_[static_cast<std::size_t>(id)].role != Role::open;
              }).first >= 0)
            return false;
        return true;
      });
      if (at < 0)
        break;
      const Node& n = nodes_[static_cast<std::size_t>(at)];
      Prim q;
      q.kind = Prim::Kind::shaft;
      q.ax = q.bx = n.x;
      q.ay = q.by = n.y;
      q.half_width = 0.5 * p_.shaft_width_m;
      q.z0 = floor_of(0) - p_.sump_m;
      q.z1 = s == 0 ? p_.box_m[2] : top;
      q.level = -1;
      shafts_.push_back(q);
    }
  }

  /// Every walk's segments as drifts (flat) or ramps.
  void to_prims() {
    for (std::size_t l = 0; l < lines_.size(); ++l) {
      const auto& line = lines_[l];
      for (std::size_t i = 0; i + 1 < line.size(); ++i) {
        const Node& a = nodes_[static_cast<std::size_t>(line[i])];
        const Node& b = nodes_[static_cast<std::size_t>(line[i + 1])];
        Prim q;
        q.kind = a.z == b.z ? Prim::Kind::drift : Prim::Kind::ramp;
        q.ax = a.x;
        q.ay = a.y;
        q.bx = b.x;
        q.by = b.y;
        q.half_width = 0.5 * p_.drift_width_m;
        q.z0 = a.z;
        q.z1 = a.z + p_.drift_height_m;
        q.rise = b.z - a.z;
        q.level = std::min(a.level, b.level);
        if (l == adit_line_)
          out_.robot_drift = out_.prims.size();
        if (l == sealed_line_)
          sealed_prims_.push_back(out_.prims.size());
        out_.drift_length_m += q.length();
        out_.prims.push_back(q);
      }
    }
    for (const Prim& q : shafts_)
      out_.prims.push_back(q);
  }

  Plug plug_at(const Prim& q, double t) const {
    const double len = std::max(q.length(), 1e-9);
    const double margin = std::max(1.0, 2.0 * p_.resolution_m);  // the shell, at any resolution
    Plug g;
    g.cx = q.ax + t * (q.bx - q.ax);
    g.cy = q.ay + t * (q.by - q.ay);
    g.ux = (q.bx - q.ax) / len;
    g.uy = (q.by - q.ay) / len;
    g.half_length = 0.5 * p_.plug_length_m;
    g.half_across = q.half_width + margin;
    g.z0 = q.floor_at(t) - margin;
    g.z1 = q.floor_at(t) + p_.drift_height_m + margin;
    return g;
  }

  /// Two plugs on the sealed branch (a third and two thirds along), then plugs_per_km across
  /// random flat drifts (not the adit, not past the frontier, not near the decline).
  void plugs() {
    if (sealed_prims_.size() >= 3) {
      const std::size_t n = sealed_prims_.size();
      out_.plugs.push_back(plug_at(out_.prims[sealed_prims_[n / 3]], 0.5));
      out_.plugs.push_back(plug_at(out_.prims[sealed_prims_[2 * n / 3]], 0.5));
    }
    std::vector<double> cumulative;
    std::vector<std::size_t> ids;
    double total = 0;
    for (std::size_t i = 0; i < out_.prims.size(); ++i) {
      const Prim& q = out_.prims[i];
      if (q.kind != Prim::Kind::drift || i == out_.robot_drift ||
          std::find(sealed_prims_.begin(), sealed_prims_.end(), i) != sealed_prims_.end() ||
          past_frontier(std::max(q.ax, q.bx) + 10.0, q.level) ||
          std::hypot(q.ax - centre_[0], q.ay - centre_[1]) < p_.decline_radius_m + 30.0 ||
          q.length() < 0.5 * kStep)
        continue;
      total += q.length();
      cumulative.push_back(total);
      ids.push_back(i);
    }
    const auto count = static_cast<int>(std::lround(p_.plugs_per_km * total / 1000.0));
    for (int i = 0; i < count && !ids.empty(); ++i) {
      const double at = rng_.uniform() * total;
      const auto which = static_cast<std::size_t>(
          std::lower_bound(cumulative.begin(), cumulative.end(), at) - cumulative.begin());
      out_.plugs.push_back(plug_at(out_.prims[ids[std::min(which, ids.size() - 1)]], 0.5));
    }
  }

  /// Unseen patches of wall, as the lattice's (drifts and ramps picked by length), and the one
  /// 2 m ahead of the robot.
  void holes() {
    std::vector<double> cumulative;
    std::vector<std::size_t> ids;
    double total = 0;
    for (std::size_t i = 0; i < out_.prims.size(); ++i)
      if (out_.prims[i].kind != Prim::Kind::shaft) {
        total += out_.prims[i].length();
        cumulative.push_back(total);
        ids.push_back(i);
      }
    const auto count = static_cast<int>(std::lround(p_.holes_per_km * total / 1000.0));
    for (int i = 0; i < count && !ids.empty(); ++i) {
      const double at = rng_.uniform() * total;
      const auto which = static_cast<std::size_t>(
          std::lower_bound(cumulative.begin(), cumulative.end(), at) - cumulative.begin());
      const Prim& q = out_.prims[ids[std::min(which, ids.size() - 1)]];
      const double t = rng_.uniform(0.1, 0.9);
      const double side = rng_.uniform() < 0.5 ? -1.0 : 1.0;
      const double z = q.floor_at(t) + rng_.uniform(0.25, 0.75) * p_.drift_height_m;
      out_.holes.push_back(wall_patch(p_, q, t, side, z));
    }
    const Prim& q = out_.prims[out_.robot_drift];  // from inside (a) west to the side (b)
    const double t = 1.0 - (p_.robot_from_side_m + 2.0) / std::max(q.length(), 1e-9);
    out_.robot_hole = out_.holes.size();
    out_.holes.push_back(
        wall_patch(p_, q, std::clamp(t, 0.0, 1.0), 1.0, q.z0 + 0.5 * p_.drift_height_m));
  }

  /// The flat open vertex of `level` nearest (x, y) that is mapped and clear of every plug.
  Vec3 known_near(int level, double x, double y) const {
    const auto [id, d] = nearest(level, x, y, kInf, [&](int i) {
      const Node& n = nodes_[static_cast<std::size_t>(i)];
      if (n.level != level || n.role != Role::open || n.z != floor_of(level) ||
          past_frontier(n.x + p_.drift_width_m, level) || n.x < 1.0 || n.y < 1.0 ||
          n.x > p_.box_m[0] - 1.0 || n.y > p_.box_m[1] - 1.0)
        return false;
      for (const Plug& g : out_.plugs)
        if (std::hypot(n.x - g.cx, n.y - g.cy) < p_.plug_length_m + p_.drift_width_m)
          return false;
      return true;
    });
    const Node& n = nodes_[static_cast<std::size_t>(std::max(id, 0))];
    return {n.x, n.y, mid_z(level)};
  }

  void queries() {
    const double W = p_.box_m[0], D = p_.box_m[1];
    const int lower = 0, upper = levels_ - 1, middle = std::min(1, levels_ - 1);
    const Vec3 robot = robot_position(p_, out_);
    auto& q = out_.queries;
    q.push_back({"robot (lowest level, west adit) to the upper level's far corner", robot,
                 known_near(upper, W, D)});
    q.push_back({"middle level, west to east", known_near(middle, 0, D), known_near(middle, W, 0)});
    q.push_back({"lowest level to upper level, across the mine", known_near(lower, W, D),
                 known_near(upper, 0, 0)});
    if (sealed_line_ != kNone) {
      const Node& end = nodes_[static_cast<std::size_t>(lines_[sealed_line_].back())];
      q.push_back({"to the dead end behind two unseen plugs (middle level)",
                   known_near(lower, 0.5 * W, 0), Vec3{end.x, end.y, mid_z(middle)}});
    }
    const Node* goal = nullptr;
    for (const int id : frontier_line_) {
      const Node& n = nodes_[static_cast<std::size_t>(id)];
      if (n.x >= frontier_x_ + p_.frontier_goal_m) {
        goal = &n;
        break;
      }
    }
    if (goal != nullptr)
      q.push_back({"robot to a goal in unknown past the frontier", robot,
                   Vec3{goal->x, goal->y, mid_z(lower)}, true});
    else
      std::fprintf(stderr, "dsp_mine_gen: warning: no drift runs %g m past the frontier\n",
                   p_.frontier_goal_m);
  }

  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  MineParams p_;
  Rng rng_;
  int levels_ = 0;
  double frontier_x_ = 0, ramp_heading_ = 0;
  std::array<double, 2> centre_{};
  std::vector<Node> nodes_;
  std::vector<std::vector<std::pair<int, double>>> adj_;
  std::vector<std::unordered_map<std::uint64_t, std::vector<int>>> index_;  ///< per level
  std::vector<std::vector<int>> lines_;  ///< walks, as vertex sequences; each becomes prims
  std::vector<int> access_, roots_, frontier_line_;  ///< roots_: access drifts' ends
  std::vector<double> access_phi_;
  int adit_inner_ = -1;
  std::size_t adit_line_ = kNone, sealed_line_ = kNone;
  std::vector<std::size_t> sealed_prims_;
  std::vector<Prim> shafts_;
  int dead_ends_ = 0, joins_ = 0, cross_cuts_ = 0, ramps_ = 0;
  double decline_turns_ = 0;
  MineLayout out_;
};

}  // namespace

MineLayout irregular_layout(const MineParams& p) {
  return IrregularBuilder(p).take();
}

}  // namespace dsp_mine
