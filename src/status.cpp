#include "dsp/status.hpp"

namespace dsp {

std::string_view to_string(Status s) {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::no_path:
      return "no_path";
    case Status::start_occupied:
      return "start_occupied";
    case Status::goal_occupied:
      return "goal_occupied";
    case Status::start_out_of_map:
      return "start_out_of_map";
    case Status::goal_out_of_map:
      return "goal_out_of_map";
    case Status::cell_out_of_map:
      return "cell_out_of_map";
    case Status::invalid_parameters:
      return "invalid_parameters";
    case Status::no_map:
      return "no_map";
    case Status::no_start:
      return "no_start";
    case Status::no_goal:
      return "no_goal";
    case Status::interrupted:
      return "interrupted";
    case Status::map_mismatch:
      return "map_mismatch";
    case Status::out_of_memory:
      return "out_of_memory";
    case Status::start_in_clearance:
      return "start_in_clearance";
    case Status::goal_in_clearance:
      return "goal_in_clearance";
  }
  return "unknown_status";
}

}  // namespace dsp
