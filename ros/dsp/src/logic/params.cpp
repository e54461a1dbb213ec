#include "dsp_node/params.hpp"

#include <cmath>
#include <string>

namespace dsp::node {

namespace {

constexpr int kMaxRisk = 64;  // CostParams::kMaxRiskRadius (checked in replanner.cpp)

std::string number(double v) {
  std::string s = std::to_string(v);
  while (s.size() > 1 && s.back() == '0') {
    s.pop_back();
  }
  if (!s.empty() && s.back() == '.') {
    s.pop_back();
  }
  return s;
}

}  // namespace

std::optional<std::string> NodeParams::validate() const {
  if (map_topic.empty()) {
    return "map_topic must not be empty";
  }
  if (risk < 0 || risk > kMaxRisk) {
    return "risk must be in [0, " + std::to_string(kMaxRisk) + "], got " + std::to_string(risk);
  }
  if (!(std::isfinite(free_cost) && free_cost > 0.0)) {
    return "free_cost must be a positive number, got " + number(free_cost);
  }
  if (!(std::isfinite(unknown_value) && unknown_value >= free_cost)) {
    return "unknown_value must be a number >= free_cost (" + number(free_cost) + "), got " +
           number(unknown_value);
  }
  if (lower_thresh < 0 || upper_thresh > 100 || lower_thresh > upper_thresh + 1) {
    return "lower_thresh and upper_thresh must satisfy 0 <= lower_thresh <= upper_thresh + 1 "
           "and upper_thresh <= 100, got " +
           std::to_string(lower_thresh) + " and " + std::to_string(upper_thresh);
  }
  if (!(std::isfinite(update_rate_s) && update_rate_s >= 0.0)) {
    return "update_rate must be >= 0 seconds (0: replan on events only), got " +
           number(update_rate_s);
  }
  if (risk_formula != "released" && risk_formula != "paper") {
    return "risk_formula must be 'released' or 'paper', got '" + risk_formula + "'";
  }
  if (!(std::isfinite(max_memory_mb) && max_memory_mb >= 0.0)) {
    return "max_memory_mb must be >= 0 (0: no bound), got " + number(max_memory_mb);
  }
  if (!(std::isfinite(marker_period_s) && marker_period_s >= 0.0)) {
    return "marker_period must be >= 0 seconds, got " + number(marker_period_s);
  }
  if (smooth != "curve" && smooth != "polyline" && smooth != "none") {
    return "smooth must be 'curve', 'polyline' or 'none', got '" + smooth + "'";
  }
  if (!(std::isfinite(robot_radius) && robot_radius >= 0.0)) {
    return "robot_radius must be a number of metres >= 0, got " + number(robot_radius);
  }
  if (odom_frame_id.empty()) {
    return "odom_frame_id must not be empty";
  }
  if (use_gazebo_odom && odom_topic.empty()) {
    return "odom_topic must not be empty when use_gazebo_odom is true";
  }
  return std::nullopt;
}

}  // namespace dsp::node
