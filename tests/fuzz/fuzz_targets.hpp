// The fuzz targets' bodies: each runs one in-memory parse entry point of dsp::io on an input and
// checks the contract every entry point shares (src/io/parse.hpp): it returns, its error is one
// line starting with the file's name, and a value it returns is consistent (a valid grid of at
// most the limit, cells inside the map, ...). The libFuzzer executables (tests/fuzz/*_fuzz.cpp)
// and the regression test (tests/io/fuzz_regression_test.cpp) both run them, so a crash input
// kept under tests/fuzz/regressions/<target>/ is replayed exactly in the normal build.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "../../src/io/octomap_oracle.hpp"
#include "../../src/io/parse.hpp"
#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/octomap_message.hpp"
#include "dsp/io/result.hpp"
#include "dsp/io/updates.hpp"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#include <sanitizer/common_interface_defs.h>
#define DSP_FUZZ_HAS_ASAN 1
#endif
#endif

namespace dsp::fuzz {

/// The grid limit of the fuzz runs: small, so that a header declaring a big map is refused
/// instead of costing a large allocation on every input (the check is the same for any limit).
inline constexpr std::uint64_t kMaxGridBytes = std::uint64_t{1} << 20;

inline io::ReadOptions options() {
  return io::ReadOptions{kMaxGridBytes};
}

/// The liboctomap oracle's limit: the box of the grid the decoder read (its limit bounds the box
/// where the decoder's bounds the blocks).
inline io::ReadOptions oracle_options(const io::Result<OccupancyGrid>& decoded) {
  return io::ReadOptions{decoded.ok()
                             ? std::max<std::uint64_t>(kMaxGridBytes, decoded.value().size())
                             : kMaxGridBytes};
}

/// The geometries the update-file target checks its cells against (2D, then 3D).
inline GridGeometry updates_geometry(bool three_d) {
  GridGeometry g;
  g.size_x = 40;
  g.size_y = 30;
  g.size_z = three_d ? 20 : 1;
  return g;
}

/// The description the PGM target reads images with (map_server's usual thresholds).
inline io::detail::RosMapDescription pgm_description() {
  io::detail::RosMapDescription d;
  d.image_path = "fuzz.pgm";
  d.resolution_m = 0.05;
  d.origin_x = -10.0;
  d.origin_y = -10.0;
  d.negate = false;
  d.occupied_thresh = 0.65;
  d.free_thresh = 0.196;
  return d;
}

/// The first violation of the error contract by `r`, or "" (also when r is ok).
template <class T>
std::string error_violation(const io::Result<T>& r, const std::string& name) {
  if (r.ok()) {
    return r.error().empty() ? "" : "ok result with an error message";
  }
  const std::string& e = r.error();
  if (e.rfind(name + ": ", 0) != 0) {
    return "error does not start with '" + name + ": ': " + e;
  }
  for (const char c : e) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      return "error holds control character " + std::to_string(static_cast<unsigned char>(c)) +
             ": " + e;
    }
  }
  // Beyond the name (which may come from the input: a ROS map's image), a message stays short.
  if (e.size() > name.size() + 1000) {
    return "error of " + std::to_string(e.size()) + " characters after the name";
  }
  return "";
}

/// `blocks`: the limit bounds what the grid's blocks take (the OctoMap readers, whose box is mostly
/// unknown space), not its cells.
inline std::string grid_violation(const io::Result<OccupancyGrid>& r, const std::string& name,
                                  bool blocks = false) {
  if (!r.ok()) {
    return error_violation(r, name);
  }
  const OccupancyGrid& grid = r.value();
  const GridGeometry& g = grid.geometry();
  if (!g.valid()) {
    return "ok grid with an invalid geometry";
  }
  if (grid.size() != g.cell_count() ||
      (blocks ? grid.memory_bytes() : grid.size()) > kMaxGridBytes) {
    return "ok grid of " + std::to_string(grid.size()) + " cells for a geometry of " +
           std::to_string(g.cell_count()) + " (limit " + std::to_string(kMaxGridBytes) + ")";
  }
  if (grid.size() > kMaxGridBytes) {
    if (!grid.states_valid()) {  // a box too big to scan densely on every input
      return "ok grid with a cell state outside free/unknown/occupied";
    }
  } else {
    for (const CellState s : grid.dense()) {
      if (static_cast<unsigned>(s) > static_cast<unsigned>(CellState::occupied)) {
        return "ok grid with a cell state outside free/unknown/occupied";
      }
    }
  }
  return "";
}

/// What `f` wrote to file descriptors 1 and 2 (at most the first 200 bytes), "" when nothing.
/// The sanitizers keep reporting to the real stderr meanwhile.
template <class F>
std::string printed_by(F&& f) {
  static std::FILE* const sink = std::tmpfile();
  static const int saved_out = dup(1);
  static const int saved_err = dup(2);
#ifdef DSP_FUZZ_HAS_ASAN
  static const bool report_fd_set = [] {
    __sanitizer_set_report_fd(reinterpret_cast<void*>(static_cast<std::intptr_t>(saved_err)));
    return true;
  }();
  (void)report_fd_set;
#endif
  if (sink == nullptr || saved_out < 0 || saved_err < 0) {
    f();
    return "";
  }
  const int fd = fileno(sink);
  const auto flush = [] {
    std::cout.flush();
    std::cerr.flush();
    std::fflush(stdout);
    std::fflush(stderr);
  };
  flush();
  if (ftruncate(fd, 0) != 0) {
    f();
    return "";
  }
  dup2(fd, 1);
  dup2(fd, 2);
  f();
  flush();
  dup2(saved_out, 1);
  dup2(saved_err, 2);
  char buffer[200];
  const ssize_t n = pread(fd, buffer, sizeof buffer, 0);
  return n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string();
}

// ---- one function per target: the violation found on `input`, or "" ----------------------------

inline std::string movingai_map(std::string_view input) {
  const std::string name = "fuzz.map";
  return grid_violation(io::detail::parse_movingai_map(input, name, options()), name);
}

inline std::string movingai_3dmap(std::string_view input) {
  const std::string name = "fuzz.3dmap";
  return grid_violation(io::detail::parse_movingai_3dmap(input, name, options()), name);
}

inline std::string ros_yaml(std::string_view input) {
  const std::string name = "maps/fuzz.yaml";
  const auto r = io::detail::parse_ros_yaml(input, name);
  if (!r.ok()) {
    return error_violation(r, name);
  }
  const io::detail::RosMapDescription& d = r.value();
  if (!(std::isfinite(d.resolution_m) && d.resolution_m > 0.0)) {
    return "ok description with resolution " + std::to_string(d.resolution_m);
  }
  if (!std::isfinite(d.origin_x) || !std::isfinite(d.origin_y)) {
    return "ok description with a non-finite origin";
  }
  if (!(0.0 <= d.free_thresh && d.free_thresh <= d.occupied_thresh && d.occupied_thresh <= 1.0)) {
    return "ok description with thresholds free " + std::to_string(d.free_thresh) + ", occupied " +
           std::to_string(d.occupied_thresh);
  }
  if (d.image_path.empty()) {
    return "ok description without an image";
  }
  for (const char c : d.image_path) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      return "ok description whose image path holds a control character";
    }
  }
  return "";
}

inline std::string ros_pgm(std::string_view input) {
  const std::string name = "fuzz.pgm";
  const io::detail::RosMapDescription d = pgm_description();
  const auto r = io::detail::parse_pgm(input, name, d, options());
  if (const std::string v = grid_violation(r, name); !v.empty() || !r.ok()) {
    return v;
  }
  const GridGeometry& g = r.value().geometry();
  if (g.size_z != 1 || g.resolution_m != d.resolution_m ||
      g.origin_m != Point{d.origin_x, d.origin_y, 0.0}) {
    return "ok grid whose geometry does not follow the description";
  }
  return "";
}

/// A yaml and its image in one input, split at the first NUL byte (the yaml never holds one):
/// what parse_ros_yaml() gives parse_pgm() as in read_ros_map(), without the files.
inline std::string ros_map(std::string_view input) {
  const std::string yaml_name = "maps/fuzz.yaml";
  const std::size_t split = std::min(input.find('\0'), input.size());
  const auto description = io::detail::parse_ros_yaml(input.substr(0, split), yaml_name);
  if (!description.ok()) {
    return error_violation(description, yaml_name);
  }
  const io::detail::RosMapDescription& d = description.value();
  const std::string_view image = split < input.size() ? input.substr(split + 1) : "";
  const auto r = io::detail::parse_pgm(image, d.image_path, d, options());
  if (const std::string v = grid_violation(r, d.image_path); !v.empty() || !r.ok()) {
    return v;
  }
  const GridGeometry& g = r.value().geometry();
  if (g.resolution_m != d.resolution_m || g.origin_m != Point{d.origin_x, d.origin_y, 0.0}) {
    return "ok grid whose geometry does not follow the yaml";
  }
  const Point far = g.to_world(Cell{g.size_x - 1, g.size_y - 1, 0});
  if (!std::isfinite(far.x) || !std::isfinite(far.y)) {
    return "ok grid whose far cell is not at a finite position";
  }
  return "";
}

/// Where the decoder's outcome differs from its oracle's (the liboctomap-based reader) on the
/// same input: both must fail, or both give the same grid (geometry and cells). "" when they agree.
inline std::string oracle_difference(const io::Result<OccupancyGrid>& decoded,
                                     const io::Result<OccupancyGrid>& oracle) {
  // The decoder's limit bounds its blocks, the oracle's the box: a refusal for size is not
  // compared (the oracle is run with the decoded box as its limit: oracle_options).
  if (!decoded.ok() && decoded.error().find("more than the limit") != std::string::npos)
    return "";
  if (decoded.ok() != oracle.ok()) {
    return decoded.ok() ? "the decoder reads a grid where liboctomap fails: " + oracle.error()
                        : "the decoder fails where liboctomap reads a grid: " + decoded.error();
  }
  if (decoded.ok() && !(decoded.value() == oracle.value())) {
    return decoded.value().geometry() == oracle.value().geometry()
               ? "the decoder's cells differ from liboctomap's"
               : "the decoder's geometry differs from liboctomap's (" +
                     size_string(decoded.value().geometry()) + " vs " +
                     size_string(oracle.value().geometry()) + ")";
  }
  return "";
}

/// A `.bt` / `.ot` file through the decoder, checked against the liboctomap-based reader.
inline std::string octomap(std::string_view input) {
  const std::string name = "fuzz.bt";
  std::string violation;
  const std::string printed = printed_by([&] {
    const auto decoded = io::detail::parse_octomap(input, name, options());
    violation = grid_violation(decoded, name, true);
    if (violation.empty()) {
      violation = oracle_difference(
          decoded, io::detail::parse_octomap_with_liboctomap(input, name, oracle_options(decoded)));
    }
  });
  if (violation.empty() && !printed.empty()) {
    violation = "printed to stdout/stderr: " + printed;
  }
  return violation;
}

/// The nodes of a binary OctoMap stream (what a `.bt` header must announce), or 0 when the
/// stream ends early or goes below the 16 levels. The harness's own count, kept simple.
inline std::uint64_t binary_node_count(std::string_view data) {
  std::vector<std::pair<unsigned, unsigned>> pending{{0u, 1u}};  // (depth, nodes still to read)
  std::uint64_t count = 1;
  std::size_t pos = 0;
  while (!pending.empty()) {
    if (pending.back().second == 0) {
      pending.pop_back();
      continue;
    }
    --pending.back().second;
    const unsigned depth = pending.back().first;
    if (data.size() - pos < 2) {
      return 0;
    }
    unsigned inner = 0;
    for (unsigned child = 0; child < 8; ++child) {
      const unsigned code =
          (static_cast<unsigned char>(data[pos + child / 4]) >> (2 * (child % 4))) & 3u;
      count += code != 0 ? 1 : 0;
      inner += code == 3 ? 1 : 0;
    }
    pos += 2;
    if (inner > 0) {
      if (depth + 1 >= 16) {
        return 0;
      }
      pending.emplace_back(depth + 1, inner);
    }
  }
  return count;
}

/// An octomap_msgs/Octomap body: the first byte chooses the encoding (bit 0: binary), the tree
/// type (bits 1-2) and the resolution (bits 3-5); the rest is the node stream. Besides the
/// contract, the grid must be the one the liboctomap-based reader gives for the file holding the
/// same stream (with the node count it needs for a `.bt`).
inline std::string octomap_message(std::string_view input) {
  if (input.empty()) {
    return "";
  }
  const auto head = static_cast<unsigned char>(input[0]);
  constexpr std::string_view kIds[] = {"OcTree", "ColorOcTree", "OcTreeStamped", "FooTree"};
  constexpr double kResolutions[] = {0.05, 0.1, 0.2, 1.0 / 3.0, 1.0, 0.0, -0.1, 1e300};
  io::OctomapMessage message;
  message.binary = (head & 1u) != 0;
  message.id = kIds[(head >> 1) & 3u];
  message.resolution = kResolutions[(head >> 3) & 7u];
  message.data = input.substr(1);
  const std::string name = "/octomap";
  std::string violation;
  const std::string printed = printed_by([&] {
    const auto decoded = io::decode_octomap_message(message, name, options());
    violation = grid_violation(decoded, name, true);
    if (!violation.empty()) {
      return;
    }
    std::ostringstream file;
    file.precision(17);
    file << (message.binary ? "# Octomap OcTree binary file\n" : "# Octomap OcTree file\n") << "id "
         << message.id << "\nsize " << (message.binary ? binary_node_count(message.data) : 1)
         << "\nres " << message.resolution << "\ndata\n"
         << message.data;
    const auto oracle =
        io::detail::parse_octomap_with_liboctomap(file.str(), name, oracle_options(decoded));
    violation = oracle_difference(decoded, oracle);
  });
  if (violation.empty() && !printed.empty()) {
    violation = "printed to stdout/stderr: " + printed;
  }
  return violation;
}

/// The checks of the three query readers; `three_d` and `optimal` say what every query must have.
inline std::string query_violation(const io::Result<std::vector<io::Query>>& r,
                                   const std::string& name, int three_d, bool optimal,
                                   bool non_negative) {
  if (!r.ok()) {
    return error_violation(r, name);
  }
  if (r.value().empty()) {
    return "ok without queries";
  }
  const bool first_3d = r.value().front().three_d;
  for (const io::Query& q : r.value()) {
    if ((three_d >= 0 && q.three_d != (three_d == 1)) || q.three_d != first_3d) {
      return "ok queries of mixed or wrong dimension";
    }
    if (!q.three_d && (q.start.z != 0 || q.goal.z != 0)) {
      return "ok 2D query with z != 0";
    }
    if (q.optimal_length.has_value() != optimal ||
        (optimal && !(std::isfinite(*q.optimal_length) && *q.optimal_length >= 0.0))) {
      return "ok query with a missing, unexpected or bad optimal length";
    }
    if (non_negative && (q.start.x < 0 || q.start.y < 0 || q.start.z < 0 || q.goal.x < 0 ||
                         q.goal.y < 0 || q.goal.z < 0)) {
      return "ok scenario query with a negative cell";
    }
  }
  return "";
}

inline std::string queries(std::string_view input) {
  const std::string name = "fuzz.queries";
  return query_violation(io::detail::parse_queries(input, name), name, -1, false, false);
}

inline std::string movingai_scen(std::string_view input) {
  const std::string name = "fuzz.scen";
  return query_violation(io::detail::parse_movingai_scen(input, name), name, 0, true, true);
}

inline std::string movingai_3dscen(std::string_view input) {
  const std::string name = "fuzz.3dscen";
  return query_violation(io::detail::parse_movingai_3dscen(input, name), name, 1, true, true);
}

inline std::string updates(std::string_view input) {
  const std::string name = "fuzz.updates";
  for (const bool three_d : {false, true}) {
    const GridGeometry g = updates_geometry(three_d);
    const auto r = io::parse_updates(input, name, g);
    if (!r.ok()) {
      if (std::string v = error_violation(r, name); !v.empty()) {
        return v;
      }
      continue;
    }
    for (const io::UpdateBatch& batch : r.value()) {
      for (const CellUpdate& u : batch) {
        if (!g.contains(u.cell)) {
          return "ok update of a cell outside the map";
        }
        if (static_cast<unsigned>(u.state) > static_cast<unsigned>(CellState::occupied)) {
          return "ok update with a bad state";
        }
      }
    }
  }
  return "";
}

inline std::string path_lines(std::string_view input) {
  const std::string name = "fuzz.json";
  const auto r = io::detail::parse_path_lines(input, name);
  if (!r.ok()) {
    return error_violation(r, name);
  }
  std::size_t previous = 0;
  for (const io::PathLine& p : r.value()) {
    if (p.line <= previous) {
      return "ok path lines out of order";
    }
    previous = p.line;
    for (const Cell& c : p.cells) {
      if (!p.three_d && c.z != 0) {
        return "ok 2D path with z != 0";
      }
    }
  }
  return "";
}

/// Every target, by the name used for its executable (<name>_fuzz) and its directories under
/// tests/fuzz/seeds and tests/fuzz/regressions.
struct Target {
  std::string_view name;
  std::string (*run)(std::string_view input);
};

inline constexpr Target kTargets[] = {
    {"movingai_map", movingai_map},
    {"movingai_3dmap", movingai_3dmap},
    {"ros_yaml", ros_yaml},
    {"ros_pgm", ros_pgm},
    {"ros_map", ros_map},
    {"octomap", octomap},
    {"octomap_message", octomap_message},
    {"queries", queries},
    {"movingai_scen", movingai_scen},
    {"movingai_3dscen", movingai_3dscen},
    {"updates", updates},
    {"path_lines", path_lines},
};

}  // namespace dsp::fuzz

/// Defines libFuzzer's entry point for target `fn` (one of the functions above): a violation is
/// printed and aborts, so libFuzzer records the input as a crash.
#define DSP_FUZZ_TARGET(fn)                                                                        \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {              \
    const std::string violation =                                                                  \
        dsp::fuzz::fn(std::string_view(reinterpret_cast<const char*>(data), size));                \
    if (!violation.empty()) {                                                                      \
      std::fprintf(stderr, "dsp fuzz target " #fn ": contract violated: %s\n", violation.c_str()); \
      std::abort();                                                                                \
    }                                                                                              \
    return 0;                                                                                      \
  }
