#include "dsp_node/worker.hpp"

#include <chrono>
#include <exception>
#include <utility>
#include <vector>

namespace dsp::node {

namespace {

std::optional<SmoothOptions> smooth_options(const NodeParams& params) {
  if (params.smooth == "none") {
    return std::nullopt;
  }
  SmoothOptions o;
  o.kind = params.smooth == "polyline" ? SmoothKind::polyline : SmoothKind::curve;
  return o;
}

}  // namespace

ReplanWorker::ReplanWorker(const NodeParams& params, WorkerCallbacks callbacks)
    : callbacks_(std::move(callbacks)),
      smooth_(smooth_options(params)),
      replanner_(params),
      thread_([this] { run(); }) {}

ReplanWorker::~ReplanWorker() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
    input_waiting_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void ReplanWorker::post_map(MapDecoder decode) {
  {
    std::lock_guard lock(mutex_);
    ++stats_.maps_posted;
    if (map_) {
      ++stats_.maps_superseded;
    }
    map_ = std::move(decode);
    input_waiting_ = true;
  }
  wake_.notify_one();
}

void ReplanWorker::post_start(const Point& p) {
  {
    std::lock_guard lock(mutex_);
    start_ = p;
    input_waiting_ = true;
  }
  wake_.notify_one();
}

void ReplanWorker::post_goal(const Point& p) {
  {
    std::lock_guard lock(mutex_);
    goal_ = p;
    input_waiting_ = true;
  }
  wake_.notify_one();
}

void ReplanWorker::post_tick() {
  {
    std::lock_guard lock(mutex_);
    tick_ = true;
  }
  wake_.notify_one();
}

std::future<PlanResult> ReplanWorker::post_query(const Point& start, const Point& stop) {
  std::future<PlanResult> f;
  {
    std::lock_guard lock(mutex_);
    queries_.push_back({start, stop, {}});
    f = queries_.back().done.get_future();
    input_waiting_ = true;
  }
  wake_.notify_one();
  return f;
}

bool ReplanWorker::wait_idle(double timeout_s) {
  std::unique_lock lock(mutex_);
  return idle_.wait_for(lock, std::chrono::duration<double>(timeout_s), [this] {
    return !busy_ && !replan_pending_ && !map_ && !start_ && !goal_ && !tick_ && queries_.empty();
  });
}

WorkerStats ReplanWorker::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void ReplanWorker::say(LogLevel level, const std::string& line) {
  if (!line.empty() && callbacks_.log) {
    callbacks_.log(level, line);
  }
}

void ReplanWorker::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] {
      return quit_ || map_ || start_ || goal_ || tick_ || !queries_.empty() || replan_pending_;
    });
    if (quit_) {
      break;
    }
    std::optional<MapDecoder> map = std::exchange(map_, std::nullopt);
    const std::optional<Point> start = std::exchange(start_, std::nullopt);
    const std::optional<Point> goal = std::exchange(goal_, std::nullopt);
    const bool tick = std::exchange(tick_, false);
    std::deque<Query> queries = std::exchange(queries_, {});
    input_waiting_ = false;
    busy_ = true;
    bool replan = std::exchange(replan_pending_, false) || tick;
    lock.unlock();

    std::uint64_t applied = 0;
    std::uint64_t rejected = 0;
    if (map) {
      io::Result<OccupancyGrid> grid = io::Result<OccupancyGrid>::failure("map decoder threw");
      try {
        grid = (*map)();
      } catch (const std::exception& e) {
        grid = io::Result<OccupancyGrid>::failure(std::string("map decoder threw: ") + e.what());
      }
      if (!grid) {
        ++rejected;
        say(LogLevel::warn, "map ignored: " + grid.error());
      } else {
        const Outcome o = replanner_.on_map(std::move(grid.value()));
        if (!o.accepted) {
          ++rejected;
          say(LogLevel::warn, o.message);
        } else {
          ++applied;
          say(LogLevel::warn, o.message);
          if (callbacks_.on_map_applied) {
            callbacks_.on_map_applied(replanner_.planner());
          }
          replan = true;
        }
      }
    }
    if (goal) {
      const Outcome o = replanner_.on_goal(*goal);
      say(o.accepted ? LogLevel::info : LogLevel::warn, o.message);
      replan = replan || o.accepted;
    }
    if (start) {
      const Outcome o = replanner_.on_start(*start);
      say(o.accepted ? LogLevel::info : LogLevel::warn, o.message);
      replan = replan || o.accepted;
    }
    for (Query& q : queries) {
      q.done.set_value(replanner_.path_between(q.start, q.stop));
      replan = true;  // the planner's start (or goal and search) was borrowed
    }

    bool interrupted = false;
    bool published = false;
    if (replan) {
      const Replan r = replanner_.replan([this] { return input_waiting_.load(); });
      interrupted = r.result.status == Status::interrupted;
      if (!interrupted) {
        if (r.changed && callbacks_.on_path) {
          callbacks_.on_path(r.result);
          published = true;
        }
        if (r.changed && smooth_ && callbacks_.on_smoothed) {
          // On the planner's map of this plan (no update can come in between: this thread).
          SmoothResult sm;
          sm.status = SmoothStatus::empty_path;
          if (r.result.ok()) {
            sm = smooth(replanner_.planner(), r.result.cells, *smooth_);
            if (!sm.ok()) {
              say(LogLevel::warn, "smoothing failed: " + std::string(to_string(sm.status)));
            }
          }
          callbacks_.on_smoothed(sm);
        }
        if (r.status != last_status_) {
          last_status_ = r.status;
          if (callbacks_.on_status) {
            callbacks_.on_status(r.status);
          }
        }
      }
    }

    lock.lock();
    stats_.maps_applied += applied;
    stats_.maps_rejected += rejected;
    stats_.replans += replan ? 1 : 0;
    stats_.interrupted += interrupted ? 1 : 0;
    stats_.paths_published += published ? 1 : 0;
    replan_pending_ = interrupted;
    busy_ = false;
    if (!replan_pending_ && !map_ && !start_ && !goal_ && !tick_ && queries_.empty()) {
      idle_.notify_all();
    }
  }
}

}  // namespace dsp::node
