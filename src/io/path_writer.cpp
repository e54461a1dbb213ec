#include "dsp/io/path_writer.hpp"

#include <nlohmann/json.hpp>

namespace dsp::io {
namespace {

nlohmann::ordered_json cell_json(const Cell& c, bool three_d) {
  return three_d ? nlohmann::ordered_json::array({c.x, c.y, c.z})
                 : nlohmann::ordered_json::array({c.x, c.y});
}

nlohmann::ordered_json point_json(const Point& p, bool three_d) {
  return three_d ? nlohmann::ordered_json::array({p.x, p.y, p.z})
                 : nlohmann::ordered_json::array({p.x, p.y});
}

nlohmann::ordered_json smoothed_json(const SmoothResult& r, bool three_d) {
  if (!r.ok())
    return nullptr;
  nlohmann::ordered_json j;
  j["kind"] = std::string(to_string(r.kind));
  nlohmann::ordered_json points = nlohmann::ordered_json::array();
  for (const Point& p : r.points)
    points.push_back(point_json(p, three_d));
  nlohmann::ordered_json cells = nlohmann::ordered_json::array();
  for (const GridPoint& v : r.vertices) {
    cells.push_back(three_d ? nlohmann::ordered_json::array({v.x, v.y, v.z})
                            : nlohmann::ordered_json::array({v.x, v.y}));
  }
  j["points"] = std::move(points);
  j["cells_xyz"] = std::move(cells);
  j["cost"] = r.cost;
  j["length_m"] = r.length_m;
  return j;
}

}  // namespace

std::string to_json_line(const PlanResult& result, const QueryInfo& query) {
  nlohmann::ordered_json j;
  j["query"] = query.index;
  j["start"] = cell_json(query.start, query.three_d);
  j["goal"] = cell_json(query.goal, query.three_d);
  j["status"] = std::string(to_string(result.status));
  if (result.ok()) {
    j["cost"] = result.cost;
    j["length"] = result.length_cells;
    j["length_m"] = result.length_m;
  } else {
    j["cost"] = nullptr;
    j["length"] = nullptr;
    j["length_m"] = nullptr;
  }
  nlohmann::ordered_json cells = nlohmann::ordered_json::array();
  for (const Cell& c : result.cells)
    cells.push_back(cell_json(c, query.three_d));
  nlohmann::ordered_json points = nlohmann::ordered_json::array();
  for (const Point& p : result.points)
    points.push_back(point_json(p, query.three_d));
  j["cells"] = std::move(cells);
  j["points"] = std::move(points);
  j["expansions"] = result.stats.expansions;
  j["safety_restarts"] = result.stats.safety_restarts;
  j["fresh_wins"] = result.stats.fresh_wins;
  j["bound_build_s"] = result.stats.bound_build_s;
  j["bound_bytes"] = result.stats.bound_bytes;
  j["time_s"] = result.stats.elapsed_s;
  if (query.optimal_length)
    j["optimal"] = *query.optimal_length;
  if (query.stage)
    j["stage"] = *query.stage;
  if (query.update_time_s)
    j["update_time_s"] = *query.update_time_s;
  if (query.smoothed != nullptr)
    j["smoothed"] = result.ok() ? smoothed_json(*query.smoothed, query.three_d)
                                : nlohmann::ordered_json(nullptr);
  return j.dump();
}

}  // namespace dsp::io
