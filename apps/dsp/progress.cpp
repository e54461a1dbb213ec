// The progress line of long runs (cli.hpp): on stderr, only when it is a terminal.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <utility>

#include "cli.hpp"

namespace dsp::cli {
namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string duration_text(double s) {
  char buf[32];
  if (s < 60.0)
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 3600.0)
    std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s) / 60,
                  static_cast<int>(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%d h %02d min", static_cast<int>(s) / 3600,
                  static_cast<int>(s) / 60 % 60);
  return buf;
}

}  // namespace

Progress::Progress(std::size_t total, std::string what)
    : active_(::isatty(STDERR_FILENO) == 1),
      total_(total),
      what_(std::move(what)),
      start_s_(now_s()) {}

Progress::~Progress() {
  finish();
}

void Progress::update(std::size_t done, std::size_t total) {
  if (!active_)
    return;
  if (total != 0)
    total_ = total;
  const double t = now_s();
  if (last_s_ >= 0.0 && t - last_s_ < 0.1)
    return;
  last_s_ = t;
  const double elapsed = t - start_s_;
  std::string line = "dsp: " + std::to_string(done) + " / " + std::to_string(total_) + " " + what_ +
                     ", " + duration_text(elapsed) + " elapsed";
  if (done > 0 && total_ > done)
    line +=
        ", about " +
        duration_text(elapsed / static_cast<double>(done) * static_cast<double>(total_ - done)) +
        " left";
  // \r back to the line's start; \033[K erases what a longer line left.
  std::fprintf(stderr, "\r%s\033[K", line.c_str());
  std::fflush(stderr);
  shown_ = true;
}

void Progress::erase() {
  if (active_ && shown_) {
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
  }
  shown_ = false;
}

void Progress::finish() {
  erase();
  active_ = false;
}

}  // namespace dsp::cli
