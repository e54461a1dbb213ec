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
// Each is timed twice: repeated in this process (`--rounds`, interleaved; the heap is warm) and as
// the first read of a fresh process (`--fresh` processes per measure, this program re-run with
// `--once`): what `dsp info` or a node's first message pays, page faults of fresh memory included.
//
//   dsp_octomap_read [--rounds N] [--fresh N] [FILE.bt ...]  (default: tests/data/octomap/*.bt)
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

double median_ms(const std::vector<double>& seconds) {
  return 1e3 * dsp::bench::quantile(seconds, 0.5);
}

/// The files one benchmark reads: a `.bt`, its node stream, and the `.ot` copy.
struct Inputs {
  std::string bt;
  Stream stream;
  std::string ot;
};

/// The measures, in table order (the first 4 on the `.bt`, the others on the `.ot`).
std::vector<Measure> make_measures(const Inputs& in) {
  const auto oracle_from_file = [](const std::string& path) {
    const std::string b = read_bytes(path);
    return dsp::io::detail::parse_octomap_with_liboctomap(b, path).ok();
  };
  std::vector<Measure> measures;
  measures.emplace_back(".bt liboctomap readBinary()", [&in] {
    octomap::OcTree tree(0.1);
    return tree.readBinary(in.bt);
  });
  measures.emplace_back(".bt before (liboctomap + leaves)",
                        [&in, oracle_from_file] { return oracle_from_file(in.bt); });
  measures.emplace_back(".bt dsp read_octomap()",
                        [&in] { return dsp::io::read_octomap(in.bt).ok(); });
  measures.emplace_back(".bt dsp decode_octomap_message()", [&in] {
    const dsp::io::OctomapMessage m{in.stream.id, in.stream.resolution, true, in.stream.data};
    return dsp::io::decode_octomap_message(m, "message").ok();
  });
  measures.emplace_back(".ot liboctomap read()", [&in] {
    const std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::read(in.ot));
    return tree != nullptr;
  });
  measures.emplace_back(".ot before (liboctomap + leaves)",
                        [&in, oracle_from_file] { return oracle_from_file(in.ot); });
  measures.emplace_back(".ot dsp read_octomap()",
                        [&in] { return dsp::io::read_octomap(in.ot).ok(); });
  return measures;
}

/// `--once I BT OT`: runs measure I once in this (fresh) process and prints its seconds.
int run_once(std::size_t index, const std::string& bt, const std::string& ot) {
  Inputs in{bt, split(read_bytes(bt)), ot};
  std::vector<Measure> measures = make_measures(in);
  if (index >= measures.size()) {
    return 2;
  }
  const Quiet quiet;
  const auto t0 = Clock::now();
  const bool ok = measures[index].run();
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  std::fprintf(stdout, "%.9f\n", seconds);
  return ok ? 0 : 1;
}

/// The seconds of measure `index` in a process of its own (the first read of a process: fresh
/// heap, the file in the page cache), or a negative number on failure.
double fresh_process_seconds(const std::string& self, std::size_t index, const Inputs& in) {
  const std::string command =
      "'" + self + "' --once " + std::to_string(index) + " '" + in.bt + "' '" + in.ot + "'";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) {
    return -1.0;
  }
  double seconds = -1.0;
  if (std::fscanf(pipe, "%lf", &seconds) != 1) {
    seconds = -1.0;
  }
  return pclose(pipe) == 0 ? seconds : -1.0;
}

bool bench_file(const std::string& self, const std::string& bt, int rounds, int fresh_rounds) {
  const std::string bytes = read_bytes(bt);
  Inputs in{bt, split(bytes), ""};
  const auto grid = dsp::io::read_octomap(bt);
  if (!grid.ok() || in.stream.data.empty()) {
    std::fprintf(stderr, "%s: %s\n", bt.c_str(),
                 grid.ok() ? "no node stream" : grid.error().c_str());
    return false;
  }
  const std::size_t grid_bytes = grid.value().size();

  // The `.ot` copy, of the type the header names (a ColorOcTree keeps its colours).
  in.ot = (std::filesystem::temp_directory_path() /
           (std::filesystem::path(bt).stem().string() + ".dsp_bench.ot"))
              .string();
  {
    const Quiet quiet;
    if (in.stream.id == "ColorOcTree") {
      octomap::ColorOcTree tree(0.1);
      if (!tree.readBinary(bt) || !tree.write(in.ot)) {
        return false;
      }
    } else {
      octomap::OcTree tree(0.1);
      if (!tree.readBinary(bt) || !tree.write(in.ot)) {
        return false;
      }
    }
  }
  const std::size_t ot_bytes = std::filesystem::file_size(in.ot);

  std::size_t leaves = 0;
  {
    const Quiet quiet;
    octomap::OcTree tree(0.1);
    tree.readBinary(bt);
    leaves = tree.getNumLeafNodes();
  }
  const dsp::GridGeometry& g = grid.value().geometry();
  std::printf("\n%s: %zu bytes (.ot copy %zu bytes, %s), %zu leaves, grid %s = %zu cells\n",
              bt.c_str(), bytes.size(), ot_bytes, in.stream.id.c_str(), leaves,
              size_string(g).c_str(), grid_bytes);

  std::vector<Measure> measures = make_measures(in);
  bool ok = run_rounds(measures, rounds);
  // Fresh processes, interleaved like the rounds.
  std::vector<std::vector<double>> fresh(measures.size());
  for (int r = 0; ok && r < fresh_rounds; ++r) {
    for (std::size_t i = 0; ok && i < measures.size(); ++i) {
      const double seconds = fresh_process_seconds(self, i, in);
      ok = seconds >= 0.0;
      fresh[i].push_back(seconds);
    }
  }
  std::filesystem::remove(in.ot);
  if (!ok) {
    std::fprintf(stderr, "%s: a measure failed\n", bt.c_str());
    return false;
  }

  std::printf(
      "| what | median ms, repeated | / liboctomap | median ms, fresh process | / liboctomap | "
      "peak heap MB |\n|---|---:|---:|---:|---:|---:|\n");
  for (std::size_t i = 0; i < measures.size(); ++i) {
    const std::size_t base = i < 4 ? 0 : 4;
    const double repeated = median_ms(measures[i].seconds);
    const double first = fresh_rounds > 0 ? median_ms(fresh[i]) : 0.0;
    const double first_base = fresh_rounds > 0 ? median_ms(fresh[base]) : 1.0;
    std::printf("| %s | %.2f | %.3f | %.2f | %.3f | %.1f |\n", measures[i].name.c_str(), repeated,
                repeated / median_ms(measures[base].seconds), first, first / first_base,
                static_cast<double>(measures[i].peak_bytes) / 1e6);
  }
  std::printf(
      "(grid %.1f MB, .bt %.2f MB, .ot %.2f MB; medians of %d rounds in this process and of %d "
      "fresh processes per measure)\n",
      static_cast<double>(grid_bytes) / 1e6, static_cast<double>(bytes.size()) / 1e6,
      static_cast<double>(ot_bytes) / 1e6, rounds, fresh_rounds);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 5 && std::string(argv[1]) == "--once") {
    return run_once(static_cast<std::size_t>(std::atoi(argv[2])), argv[3], argv[4]);
  }
  const std::string self = std::filesystem::canonical("/proc/self/exe").string();
  int rounds = 15;
  int fresh_rounds = 5;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--rounds" && i + 1 < argc) {
      rounds = std::max(1, std::atoi(argv[++i]));
    } else if (arg == "--fresh" && i + 1 < argc) {
      fresh_rounds = std::max(0, std::atoi(argv[++i]));
    } else if (arg == "--help" || arg == "-h") {
      std::printf("usage: dsp_octomap_read [--rounds N] [--fresh N] [FILE.bt ...]\n");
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
    ok = bench_file(self, f, rounds, fresh_rounds) && ok;
  }
  return ok ? 0 : 1;
}
