#include "dsp_node/node.hpp"

#include <algorithm>
#include <span>
#include <utility>

#include "dsp_node/map_convert.hpp"
#include "dsp_node/octomap_convert.hpp"
#include "dsp_node/worker.hpp"

namespace dsp::node {

namespace {

PathOut to_path_out(const PlanResult& r) {
  PathOut out;
  out.ok = r.ok();
  out.status = std::string(dsp::to_string(r.status));
  if (out.ok) {
    out.cost = r.cost;
    out.points.reserve(r.points.size());
    for (const Point& p : r.points) {
      out.points.push_back({p.x, p.y, p.z});
    }
  }
  return out;
}

MapCells map_cells(const Planner& planner) {
  MapCells out;
  const OccupancyGrid& grid = planner.grid();
  const GridGeometry& g = grid.geometry();
  out.resolution = g.resolution_m;
  const double free_cost = planner.params().free_cost;
  const double unknown_cost = planner.params().unknown_cost;
  // 0: not shown, 1: occupied, 2: a risk cost (free or unknown within the risk radius).
  const std::vector<CellState> cells = grid.dense();  // linear order, read cell by cell below
  auto kind = [&](std::size_t i) {
    const CellState s = cells[i];
    if (s == CellState::occupied) {
      return 1;
    }
    const double base = s == CellState::free ? free_cost : unknown_cost;
    return planner.cell_cost(g.cell(i)) > base ? 2 : 0;
  };
  std::size_t count[3] = {0, 0, 0};
  for (std::size_t i = 0; i < grid.size(); ++i) {
    ++count[kind(i)];
  }
  out.occupied_total = count[1];
  out.risk_total = count[2];
  const std::size_t stride[3] = {0, (count[1] + kMaxMarkerCells - 1) / kMaxMarkerCells,
                                 (count[2] + kMaxMarkerCells - 1) / kMaxMarkerCells};
  out.occupied.reserve(std::min(count[1], kMaxMarkerCells));
  out.risk.reserve(std::min(count[2], kMaxMarkerCells));
  std::size_t seen[3] = {0, 0, 0};
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const int k = kind(i);
    if (k == 0 || seen[k]++ % stride[k] != 0) {
      continue;
    }
    const Point w = g.to_world(g.cell(i));
    (k == 1 ? out.occupied : out.risk).push_back({w.x, w.y, w.z});
  }
  return out;
}

}  // namespace

struct Node::Impl {
  Impl(const NodeParams& p, NodeCallbacks cb) : params(p), callbacks(std::move(cb)) {
    WorkerCallbacks w;
    w.on_path = [this](const PlanResult& r) {
      if (callbacks.on_path) {
        callbacks.on_path(to_path_out(r));
      }
    };
    w.on_smoothed = [this](const SmoothResult& r) {
      if (callbacks.on_smoothed) {
        std::vector<Vec3> points;
        if (r.ok()) {
          points.reserve(r.points.size());
          for (const Point& q : r.points) {
            points.push_back({q.x, q.y, q.z});
          }
        }
        callbacks.on_smoothed(points);
      }
    };
    w.on_status = callbacks.on_status;
    w.log = callbacks.log;
    w.on_map_applied = [this](const Planner& planner) {
      if (callbacks.on_map_cells && callbacks.wants_map_cells && callbacks.wants_map_cells()) {
        callbacks.on_map_cells(map_cells(planner));
      }
    };
    worker = std::make_unique<ReplanWorker>(p, std::move(w));
  }

  NodeParams params;
  NodeCallbacks callbacks;
  std::unique_ptr<ReplanWorker> worker;  // last: destroyed (joined) first
};

Node::Node(const NodeParams& params, NodeCallbacks callbacks)
    : impl_(std::make_unique<Impl>(params, std::move(callbacks))) {}

Node::~Node() = default;

void Node::post_grid(std::shared_ptr<const void> owner, const GridMessage& msg, std::string name) {
  const Thresholds t{impl_->params.lower_thresh, impl_->params.upper_thresh};
  impl_->worker->post_map([owner = std::move(owner), msg, t, name = std::move(name)]() {
    OccupancyGridFields f;
    f.width = msg.width;
    f.height = msg.height;
    f.resolution = msg.resolution;
    f.origin_x = msg.origin.x;
    f.origin_y = msg.origin.y;
    f.origin_z = msg.origin.z;
    f.qx = msg.qx;
    f.qy = msg.qy;
    f.qz = msg.qz;
    f.qw = msg.qw;
    f.data = std::span<const std::int8_t>(msg.data, msg.data_size);
    return grid_from_occupancy(f, t, name);
  });
}

void Node::post_octomap(std::shared_ptr<const void> owner, const OctomapMessage& msg,
                        std::string name) {
  const auto max_bytes = static_cast<std::uint64_t>(impl_->params.max_memory_mb * 1e6);
  impl_->worker->post_map([owner = std::move(owner), msg, name = std::move(name), max_bytes]() {
    OctomapFields f;
    f.id = msg.id;
    f.resolution = msg.resolution;
    f.binary = msg.binary;
    f.data = std::string_view(msg.data, msg.data_size);
    return grid_from_octomap(f, name, max_bytes);
  });
}

void Node::post_start(const Vec3& p) {
  impl_->worker->post_start({p.x, p.y, p.z});
}
void Node::post_goal(const Vec3& p) {
  impl_->worker->post_goal({p.x, p.y, p.z});
}
void Node::post_tick() {
  impl_->worker->post_tick();
}

PathOut Node::path_between(const Vec3& start, const Vec3& stop) {
  return to_path_out(
      impl_->worker->post_query({start.x, start.y, start.z}, {stop.x, stop.y, stop.z}).get());
}

}  // namespace dsp::node
