#include "ros_node.hpp"

#include <std_msgs/String.h>
#include <visualization_msgs/Marker.h>

#include <string>
#include <utility>

namespace dsp::node {

namespace {

/// A std::shared_ptr that keeps a message's boost::shared_ptr alive.
template <class Message>
std::shared_ptr<const void> keep(const boost::shared_ptr<Message>& msg) {
  return std::shared_ptr<const void>(msg.get(), [msg](const void*) {});
}

std::string point_string(const geometry_msgs::Point& p) {
  return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) + ")";
}

}  // namespace

NodeParams read_params(const ros::NodeHandle& pnh) {
  NodeParams p;
  pnh.param("map_topic", p.map_topic, p.map_topic);
  pnh.param("use_3d", p.use_3d, p.use_3d);
  pnh.param("risk", p.risk, p.risk);
  pnh.param("unknown_value", p.unknown_value, p.unknown_value);
  pnh.param("lower_thresh", p.lower_thresh, p.lower_thresh);
  pnh.param("upper_thresh", p.upper_thresh, p.upper_thresh);
  pnh.param("update_rate", p.update_rate_s, p.update_rate_s);
  pnh.param("use_gazebo_odom", p.use_gazebo_odom, p.use_gazebo_odom);
  pnh.param("odom_topic", p.odom_topic, p.odom_topic);
  pnh.param("odom_frame_id", p.odom_frame_id, p.odom_frame_id);
  pnh.param("base_link_frame", p.base_link_frame, p.base_link_frame);
  pnh.param("free_cost", p.free_cost, p.free_cost);
  pnh.param("risk_formula", p.risk_formula, p.risk_formula);
  pnh.param("max_memory_mb", p.max_memory_mb, p.max_memory_mb);
  pnh.param("marker_period", p.marker_period_s, p.marker_period_s);
  pnh.param("smooth", p.smooth, p.smooth);
  pnh.param("crossing_bound", p.crossing_bound, p.crossing_bound);
  pnh.param("robot_radius", p.robot_radius, p.robot_radius);
  return p;
}

RosNode::RosNode(ros::NodeHandle& nh, const NodeParams& params) : params_(params) {
  path_pub_ = nh.advertise<nav_msgs::Path>("dsp/path", 1, /*latch=*/true);
  if (params_.smooth != "none") {
    splinepath_pub_ = nh.advertise<nav_msgs::Path>("dsp/splinepath", 1, /*latch=*/true);
  }
  status_pub_ = nh.advertise<std_msgs::String>("dsp/status", 1, /*latch=*/true);
  marker_pub_ = nh.advertise<visualization_msgs::Marker>("dsp/occupancy_map", 2);

  NodeCallbacks cb;
  cb.on_path = [this](const PathOut& p) { path_pub_.publish(to_path(p.points)); };
  cb.on_smoothed = [this](const std::vector<Vec3>& points) {
    splinepath_pub_.publish(to_path(points));
  };
  cb.on_status = [this](const std::string& line) {
    std_msgs::String msg;
    msg.data = line;
    status_pub_.publish(msg);
    ROS_INFO_STREAM("dsp: " << line);
  };
  cb.log = [](LogLevel level, const std::string& line) {
    if (level == LogLevel::info) {
      ROS_INFO_STREAM("dsp: " << line);
    } else {
      ROS_WARN_STREAM("dsp: " << line);
    }
  };
  cb.wants_map_cells = [this] { return wants_map_cells(); };
  cb.on_map_cells = [this](const MapCells& cells) { publish_markers(cells); };
  node_ = std::make_unique<Node>(params_, std::move(cb));

  // Queues of 1: only the newest map matters (the worker also drops a map still waiting).
  if (params_.use_3d) {
    map_sub_ = nh.subscribe(params_.map_topic, 1, &RosNode::on_octomap, this);
  } else {
    map_sub_ = nh.subscribe(params_.map_topic, 1, &RosNode::on_occupancy_grid, this);
  }
  start_sub_ = nh.subscribe("dsp/set_start", 10, &RosNode::on_start, this);
  goal_sub_ = nh.subscribe("dsp/set_goal", 10, &RosNode::on_goal, this);
  if (params_.use_gazebo_odom) {
    odom_sub_ = nh.subscribe(params_.odom_topic, 1, &RosNode::on_odom, this);
  }
  path_cost_srv_ = nh.advertiseService("dsp/path_cost", &RosNode::on_path_cost, this);
  if (params_.update_rate_s > 0.0) {
    timer_ = nh.createWallTimer(ros::WallDuration(params_.update_rate_s), &RosNode::on_timer, this);
  }
  ROS_INFO_STREAM("dsp: waiting for "
                  << (params_.use_3d ? "octomap_msgs/Octomap" : "nav_msgs/OccupancyGrid") << " on "
                  << map_sub_.getTopic());
}

void RosNode::on_octomap(const octomap_msgs::Octomap::ConstPtr& msg) {
  OctomapMessage m;
  m.id = msg->id;
  m.resolution = msg->resolution;
  m.binary = msg->binary;
  m.data = reinterpret_cast<const char*>(msg->data.data());
  m.data_size = msg->data.size();
  node_->post_octomap(keep(msg), m,
                      "octomap message (seq " + std::to_string(msg->header.seq) + ")");
}

void RosNode::on_occupancy_grid(const nav_msgs::OccupancyGrid::ConstPtr& msg) {
  GridMessage m;
  m.width = msg->info.width;
  m.height = msg->info.height;
  m.resolution = msg->info.resolution;
  const auto& o = msg->info.origin;
  m.origin = {o.position.x, o.position.y, o.position.z};
  m.qx = o.orientation.x;
  m.qy = o.orientation.y;
  m.qz = o.orientation.z;
  m.qw = o.orientation.w;
  m.data = msg->data.data();
  m.data_size = msg->data.size();
  node_->post_grid(keep(msg), m, "occupancy grid (seq " + std::to_string(msg->header.seq) + ")");
}

void RosNode::on_start(const geometry_msgs::Point::ConstPtr& msg) {
  node_->post_start({msg->x, msg->y, msg->z});
}

void RosNode::on_goal(const geometry_msgs::Point::ConstPtr& msg) {
  node_->post_goal({msg->x, msg->y, msg->z});
}

void RosNode::on_odom(const nav_msgs::Odometry::ConstPtr& msg) {
  const auto& p = msg->pose.pose.position;
  node_->post_start({p.x, p.y, p.z});
}

void RosNode::on_timer(const ros::WallTimerEvent&) {
  node_->post_tick();
}

bool RosNode::on_path_cost(dsp::pathCost::Request& req, dsp::pathCost::Response& res) {
  const PathOut p = node_->path_between({req.start.x, req.start.y, req.start.z},
                                        {req.stop.x, req.stop.y, req.stop.z});
  if (!p.ok) {
    ROS_WARN_STREAM("dsp: path_cost from " << point_string(req.start) << " to "
                                           << point_string(req.stop) << ": " << p.status);
    return false;
  }
  res.cost = p.cost;
  res.path = to_path(p.points);
  return true;
}

nav_msgs::Path RosNode::to_path(const std::vector<Vec3>& points) const {
  nav_msgs::Path path;
  path.header.frame_id = params_.odom_frame_id;
  path.header.stamp = ros::Time::now();
  path.poses.reserve(points.size());
  for (const Vec3& v : points) {
    geometry_msgs::PoseStamped pose;
    pose.header = path.header;
    pose.pose.position.x = v.x;
    pose.pose.position.y = v.y;
    pose.pose.position.z = v.z;
    pose.pose.orientation.w = 1.0;
    path.poses.push_back(pose);
  }
  return path;
}

bool RosNode::wants_map_cells() {
  // Throttled, and skipped while nobody listens: a 33 M-cell map makes markers of millions of
  // cubes.
  const auto now = std::chrono::steady_clock::now();
  if (marker_pub_.getNumSubscribers() == 0 ||
      now - last_markers_ < std::chrono::duration<double>(params_.marker_period_s)) {
    return false;
  }
  last_markers_ = now;
  return true;
}

void RosNode::publish_markers(const MapCells& cells) {
  visualization_msgs::Marker occupied;
  occupied.header.frame_id = params_.odom_frame_id;
  occupied.header.stamp = ros::Time::now();
  occupied.ns = "dsp_occupied";
  occupied.id = 0;
  occupied.type = visualization_msgs::Marker::CUBE_LIST;
  occupied.action = visualization_msgs::Marker::ADD;
  occupied.pose.orientation.w = 1.0;
  occupied.scale.x = occupied.scale.y = occupied.scale.z = cells.resolution;
  occupied.color.r = 0.2f;
  occupied.color.g = 0.2f;
  occupied.color.b = 0.8f;
  occupied.color.a = 1.0f;
  visualization_msgs::Marker risk = occupied;
  risk.ns = "dsp_risk";
  risk.id = 1;
  risk.color.r = 1.0f;
  risk.color.g = 0.5f;
  risk.color.b = 0.0f;
  risk.color.a = 0.4f;
  auto fill = [](visualization_msgs::Marker& m, const std::vector<Vec3>& points) {
    m.points.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      m.points[i].x = points[i].x;
      m.points[i].y = points[i].y;
      m.points[i].z = points[i].z;
    }
  };
  fill(occupied, cells.occupied);
  fill(risk, cells.risk);
  marker_pub_.publish(occupied);
  marker_pub_.publish(risk);
}

}  // namespace dsp::node
