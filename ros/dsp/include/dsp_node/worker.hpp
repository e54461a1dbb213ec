// Runs a Replanner on a thread of its own, so that a long plan never blocks message handling.
//
// Inputs are posted from any thread and return at once. The worker keeps the newest of each kind:
// a map posted while another still waits replaces it (the older one is never decoded), likewise
// a start or a goal. A plan in progress is interrupted (Planner's StopCondition) as soon as a map,
// start or goal arrives, which is applied before the plan resumes. Maps are decoded on the worker
// thread too (a map message is posted as a function that decodes it).
//
// Publish policy: on_path is called when the path changed (Replan::changed), never for an
// unchanged path, on events and timer ticks alike (dsp/path is latched, so a late subscriber
// still gets the current one); on_status whenever the status line changes.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "dsp/io/result.hpp"
#include "dsp/smooth.hpp"
#include "dsp_node/node.hpp"
#include "dsp_node/replanner.hpp"

namespace dsp::node {

struct WorkerCallbacks {
  /// A changed path (status ok) or none any more (result.cells empty, status says why).
  std::function<void(const PlanResult&)> on_path;
  /// The smoothed version of each path given to on_path (params.smooth != "none"): its points
  /// in metres, empty when there is no path or smoothing failed (the status says why).
  std::function<void(const SmoothResult&)> on_smoothed;
  /// The status line, when it changed.
  std::function<void(const std::string&)> on_status;
  /// Reasons for rejected input, rebuilds and the like; each said once.
  std::function<void(LogLevel, const std::string&)> log;
  /// After each applied map, on the worker thread (markers; read the planner, do not keep it).
  std::function<void(const Planner&)> on_map_applied;
};

/// Counters for tests and diagnostics.
struct WorkerStats {
  std::uint64_t maps_posted = 0;
  std::uint64_t maps_superseded = 0;  ///< replaced while waiting, never decoded
  std::uint64_t maps_applied = 0;
  std::uint64_t maps_rejected = 0;
  std::uint64_t replans = 0;
  std::uint64_t interrupted = 0;  ///< plans stopped by newer input (resumed afterwards)
  std::uint64_t paths_published = 0;
};

class ReplanWorker {
 public:
  using MapDecoder = std::function<io::Result<OccupancyGrid>()>;

  /// Starts the thread. Precondition: params.validate() succeeded.
  ReplanWorker(const NodeParams& params, WorkerCallbacks callbacks);
  /// Stops the thread (a plan in progress is interrupted).
  ~ReplanWorker();
  ReplanWorker(const ReplanWorker&) = delete;
  ReplanWorker& operator=(const ReplanWorker&) = delete;

  void post_map(MapDecoder decode);
  void post_start(const Point& p);
  void post_goal(const Point& p);
  /// A timer tick: replan (the start may have moved).
  void post_tick();
  /// The service: runs on the worker between replans; the future is ready when it ran.
  std::future<PlanResult> post_query(const Point& start, const Point& stop);

  /// Blocks until every posted input has been handled and no replan is pending, or `timeout_s`
  /// passed. True when idle.
  bool wait_idle(double timeout_s);
  [[nodiscard]] WorkerStats stats() const;

 private:
  struct Query {
    Point start;
    Point stop;
    std::promise<PlanResult> done;
  };
  void run();
  void say(LogLevel level, const std::string& line);

  WorkerCallbacks callbacks_;
  std::optional<SmoothOptions> smooth_;  // nullopt: smoothing off
  Replanner replanner_;                  // touched by the worker thread only

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable idle_;
  std::optional<MapDecoder> map_;
  std::optional<Point> start_;
  std::optional<Point> goal_;
  bool tick_ = false;
  std::deque<Query> queries_;
  bool busy_ = false;
  bool replan_pending_ = false;  // the last replan was interrupted, or input asks for one
  bool quit_ = false;
  std::atomic<bool> input_waiting_{false};  // read by the plan's stop condition
  WorkerStats stats_;
  std::string last_status_;
  std::thread thread_;  // last: started after everything above exists
};

}  // namespace dsp::node
