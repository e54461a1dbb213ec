// dsp_octomap_read: what reading an OctoMap costs, against liboctomap on the same files in the
// same run. For each `.bt` file (and a `.ot` copy written by liboctomap, of the tree type the
// `.bt` names) it times, in interleaved rounds, and prints the medians:
//
//   liboctomap   readBinary() (`.bt`) or AbstractOcTree::read() (`.ot`) of the file: the pointer
//                tree alone, no grid
//   before       the reader dsp had before its own decoder: the file checked, read by liboctomap,
//                its leaves walked into the grid (detail::parse_octomap_with_liboctomap)
//   dsp          read_octomap(): file to grid
//   message      decode_octomap_message() on the node stream held in memory (what a ROS node
//                does with a message), `.bt` stream only
//
// and the peak heap each needed (operator new counted in one extra, untimed run: memory allocated
// during the read and not yet freed, the result included), next to the grid's and the file's
// bytes.
//
//   dsp_octomap_read [--rounds N] [FILE.bt ...]     (default: the shipped tests/data/octomap/*.bt)
#include <malloc.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#include "../src/io/octomap_oracle.hpp"
#include "../src/io/parse.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/octomap_message.hpp"
#include "quantile.hpp"

// ---- heap accounting: every operator new / delete of the process ------------------------------

namespace {
// Signed: a block allocated before a counted window and freed inside it takes g_live below 0.
std::atomic<std::int64_t> g_live{0};
std::atomic<std::int64_t> g_peak{0};
/// Off during the timed rounds: the accounting would slow down liboctomap's many small
/// allocations more than dsp's few large ones.
std::atomic<bool> g_counting{false};

void* counted_alloc(std::size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) {
    throw std::bad_alloc();
  }
  if (!g_counting.load(std::memory_order_relaxed)) {
    return p;
  }
  const std::int64_t live = g_live += static_cast<std::int64_t>(malloc_usable_size(p));
  std::int64_t peak = g_peak.load();
  while (live > peak && !g_peak.compare_exchange_weak(peak, live)) {
  }
  return p;
}

void counted_free(void* p) {
  if (p != nullptr) {
    if (g_counting.load(std::memory_order_relaxed)) {
      g_live -= static_cast<std::int64_t>(malloc_usable_size(p));
    }
    std::free(p);
  }
}
}  // namespace

void* operator new(std::size_t n) {
  return counted_alloc(n);
}
void* operator new[](std::size_t n) {
  return counted_alloc(n);
}
void operator delete(void* p) noexcept {
  counted_free(p);
}
void operator delete[](void* p) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  counted_free(p);
}

namespace {

using Clock = std::chrono::steady_clock;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The node stream of a `.bt` file (after its "data" line) and the header's id and resolution.
struct Stream {
  std::string id;
  double resolution = 0.0;
  std::string data;
};

Stream split(const std::string& bytes) {
  Stream s;
  const std::size_t data_at = bytes.find("\ndata\n");
  const std::size_t id_at = bytes.find("\nid ");
  const std::size_t res_at = bytes.find("\nres ");
  if (data_at == std::string::npos || id_at == std::string::npos || res_at == std::string::npos) {
    return s;
  }
  s.id = bytes.substr(id_at + 4, bytes.find('\n', id_at + 4) - id_at - 4);
  s.resolution = std::stod(bytes.substr(res_at + 5, 40));
  s.data = bytes.substr(data_at + 6);
  return s;
}

struct Measure {
  Measure(std::string n, std::function<bool()> r) : name(std::move(n)), run(std::move(r)) {}
  std::string name;
  std::function<bool()> run;  ///< false: the read failed
  std::vector<double> seconds;
  std::size_t peak_bytes = 0;
};

/// Keeps liboctomap's std::cout / std::cerr chatter out of the table.
class Quiet {
 public:
  Quiet() : err_(std::cerr.rdbuf(sink_.rdbuf())), out_(std::cout.rdbuf(sink_.rdbuf())) {}
  ~Quiet() {
    std::cerr.rdbuf(err_);
    std::cout.rdbuf(out_);
  }
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;

 private:
  std::ostringstream sink_;
  std::streambuf* err_;
  std::streambuf* out_;
};

/// First one untimed round per measure with the heap counted (peak above what was live before),
/// then `rounds` timed rounds without counting, every measure once per round, in order.
bool run_rounds(std::vector<Measure>& measures, int rounds) {
  for (Measure& m : measures) {
    g_live = 0;
    g_peak = 0;
    g_counting = true;
    bool ok = false;
    {
      const Quiet quiet;
      ok = m.run();
    }
    g_counting = false;
    m.peak_bytes = static_cast<std::size_t>(std::max<std::int64_t>(0, g_peak.load()));
    if (!ok) {
      std::fprintf(stderr, "%s failed\n", m.name.c_str());
      return false;
    }
  }
  for (int r = 0; r < rounds; ++r) {
    for (Measure& m : measures) {
      const Quiet quiet;
      const auto t0 = Clock::now();
      const bool ok = m.run();
      m.seconds.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      if (!ok) {
        return false;
      }
    }
  }
  return true;
}

double median_ms(const Measure& m) {
  return 1e3 * dsp::bench::quantile(m.seconds, 0.5);
}

bool bench_file(const std::string& bt, int rounds) {
  const std::string bytes = read_bytes(bt);
  const Stream stream = split(bytes);
  const auto grid = dsp::io::read_octomap(bt);
  if (!grid.ok() || stream.data.empty()) {
    std::fprintf(stderr, "%s: %s\n", bt.c_str(),
                 grid.ok() ? "no node stream" : grid.error().c_str());
    return false;
  }
  const std::size_t grid_bytes = grid.value().size();

  // The `.ot` copy, of the type the header names (a ColorOcTree keeps its colours).
  const std::filesystem::path ot = std::filesystem::temp_directory_path() /
                                   (std::filesystem::path(bt).stem().string() + ".dsp_bench.ot");
  {
    const Quiet quiet;
    if (stream.id == "ColorOcTree") {
      octomap::ColorOcTree tree(0.1);
      if (!tree.readBinary(bt) || !tree.write(ot.string())) {
        return false;
      }
    } else {
      octomap::OcTree tree(0.1);
      if (!tree.readBinary(bt) || !tree.write(ot.string())) {
        return false;
      }
    }
  }
  const std::size_t ot_bytes = std::filesystem::file_size(ot);

  std::size_t leaves = 0;
  {
    const Quiet quiet;
    octomap::OcTree tree(0.1);
    tree.readBinary(bt);
    leaves = tree.getNumLeafNodes();
  }
  const dsp::GridGeometry& g = grid.value().geometry();
  std::printf("\n%s: %zu bytes (.ot copy %zu bytes, %s), %zu leaves, grid %s = %zu cells\n",
              bt.c_str(), bytes.size(), ot_bytes, stream.id.c_str(), leaves, size_string(g).c_str(),
              grid_bytes);

  const auto oracle_from_file = [](const std::string& path) {
    const std::string b = read_bytes(path);
    return dsp::io::detail::parse_octomap_with_liboctomap(b, path).ok();
  };
  std::vector<Measure> measures;
  measures.push_back({".bt liboctomap readBinary()", [&] {
                        octomap::OcTree tree(0.1);
                        return tree.readBinary(bt);
                      }});
  measures.push_back({".bt before (liboctomap + leaves)", [&] { return oracle_from_file(bt); }});
  measures.push_back({".bt dsp read_octomap()", [&] { return dsp::io::read_octomap(bt).ok(); }});
  measures.push_back(
      {".bt dsp decode_octomap_message()", [&] {
         const dsp::io::OctomapMessage m{stream.id, stream.resolution, true, stream.data};
         return dsp::io::decode_octomap_message(m, "message").ok();
       }});
  measures.push_back({".ot liboctomap read()", [&] {
                        const std::unique_ptr<octomap::AbstractOcTree> tree(
                            octomap::AbstractOcTree::read(ot.string()));
                        return tree != nullptr;
                      }});
  measures.push_back({".ot before (liboctomap + leaves)", [&] { return oracle_from_file(ot); }});
  measures.push_back(
      {".ot dsp read_octomap()", [&] { return dsp::io::read_octomap(ot.string()).ok(); }});
  const bool ok = run_rounds(measures, rounds);
  std::filesystem::remove(ot);
  if (!ok) {
    return false;
  }

  std::printf("| what | median ms | / liboctomap | peak heap MB |\n|---|---:|---:|---:|\n");
  for (std::size_t i = 0; i < measures.size(); ++i) {
    const Measure& m = measures[i];
    const Measure& base = measures[i < 4 ? 0 : 4];
    std::printf("| %s | %.2f | %.3f | %.1f |\n", m.name.c_str(), median_ms(m),
                median_ms(m) / median_ms(base), static_cast<double>(m.peak_bytes) / 1e6);
  }
  std::printf("(grid %.1f MB, .bt %.2f MB, .ot %.2f MB; %d rounds)\n",
              static_cast<double>(grid_bytes) / 1e6, static_cast<double>(bytes.size()) / 1e6,
              static_cast<double>(ot_bytes) / 1e6, rounds);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 15;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--rounds" && i + 1 < argc) {
      rounds = std::max(1, std::atoi(argv[++i]));
    } else if (arg == "--help" || arg == "-h") {
      std::printf("usage: dsp_octomap_read [--rounds N] [FILE.bt ...]\n");
      return 0;
    } else {
      files.push_back(arg);
    }
  }
  if (files.empty()) {
    const std::string dir = std::string(DSP_TEST_DATA_DIR) + "/octomap";
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (entry.path().extension() == ".bt") {
        files.push_back(entry.path().string());
      }
    }
    std::sort(files.begin(), files.end());
  }
  bool ok = true;
  for (const std::string& f : files) {
    ok = bench_file(f, rounds) && ok;
  }
  return ok ? 0 : 1;
}
