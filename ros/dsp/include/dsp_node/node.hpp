// The node as the ROS layer sees it: plain C++17 types in, plain types out, no ROS and no dsp
// headers (ROS 1's message headers do not compile as C++20, the library's headers need it).
// A ROS 2 node would use this same interface.
//
// Everything runs on the worker thread of ReplanWorker (worker.hpp: supersession of waiting maps,
// interruption of a plan by newer input, the publish policy); the callbacks are called there.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dsp_node/params.hpp"

namespace dsp::node {

struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

/// A nav_msgs/OccupancyGrid's fields (see map_convert.hpp for the interpretation).
struct GridMessage {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  double resolution = 0.0;
  Vec3 origin;                                    ///< info.origin.position
  double qx = 0.0, qy = 0.0, qz = 0.0, qw = 1.0;  ///< info.origin.orientation
  const std::int8_t* data = nullptr;              ///< data.data(), kept alive by the owner
  std::size_t data_size = 0;
};

/// An octomap_msgs/Octomap's fields.
struct OctomapMessage {
  std::string id;
  double resolution = 0.0;
  bool binary = true;
  const char* data = nullptr;  ///< data.data(), kept alive by the owner
  std::size_t data_size = 0;
};

struct PathOut {
  bool ok = false;           ///< false: no path (status says why); points is then empty
  std::string status;        ///< a dsp::Status name: "ok", "no_path", "goal_out_of_map", ...
  double cost = 0.0;         ///< D*+ cost of the path
  std::vector<Vec3> points;  ///< cell centres, start first, metres in the map frame
};

/// At most this many cells per marker: a 33 M-cell OctoMap has millions of occupied and risk
/// cells, and rviz chokes on markers of that size. Above it every k-th cell is kept.
inline constexpr std::size_t kMaxMarkerCells = 1000000;

/// The map's cells for the markers: centres of occupied cells and of free or unknown cells with
/// a risk cost (within the risk radius of an obstacle), in linear-index order, thinned to every
/// k-th cell when there are more than kMaxMarkerCells.
struct MapCells {
  double resolution = 0.0;
  std::vector<Vec3> occupied;
  std::vector<Vec3> risk;
  std::size_t occupied_total = 0;  ///< before thinning
  std::size_t risk_total = 0;
};

enum class LogLevel { info, warn, error };

struct NodeCallbacks {
  std::function<void(const PathOut&)> on_path;  ///< a changed path (or none any more)
  /// The smoothed path (dsp/splinepath) after each on_path, unless params.smooth is "none":
  /// points in metres, start first; empty when there is no path.
  std::function<void(const std::vector<Vec3>&)> on_smoothed;
  std::function<void(const std::string&)> on_status;      ///< the status line, when it changed
  std::function<void(LogLevel, const std::string&)> log;  ///< rejected input etc., once each
  /// After a map was applied: true when on_map_cells should be called for it (throttling and
  /// "is anybody listening" are the caller's).
  std::function<bool()> wants_map_cells;
  std::function<void(const MapCells&)> on_map_cells;
};

class Node {
 public:
  /// Precondition: params.validate() returned nullopt.
  Node(const NodeParams& params, NodeCallbacks callbacks);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  /// `owner` keeps the message (and so `msg.data`) alive until the worker has decoded it.
  void post_grid(std::shared_ptr<const void> owner, const GridMessage& msg, std::string name);
  void post_octomap(std::shared_ptr<const void> owner, const OctomapMessage& msg, std::string name);
  void post_start(const Vec3& p);
  void post_goal(const Vec3& p);
  void post_tick();
  /// The path and cost from start to stop on the current map (the service); blocks until the
  /// worker has answered.
  PathOut path_between(const Vec3& start, const Vec3& stop);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dsp::node
