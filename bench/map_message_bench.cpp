// A changed map message to a new path (the target: on the 0.2 m mine, with 1% of the
// mapped blocks changed, <= 1/20 of read + build + fresh plan). In one process, interleaved:
//  A. the fresh pipeline on the changed map M': read_map(M'.bt), Planner::set_map,
//     plan(start, goal);
//  B. the message pipeline on a planner that has planned on M (set up untimed in each round):
//     decode_octomap_message(M' body) -> Planner::update_map -> plan() from the same start.
// B's cost must equal A's (a fresh planner on M') to 1e-9 relative, else the exit status is 1.
// With --diagnose 1 also C: the same changes through update_cells (no decode, no compare) and
// plan(), on a planner set up as B's (its cost is checked too): what the message path costs
// over the planner's own repair.
//
//   dsp_map_message [--map build/mines/mine_0.2.bt] [--query "sx sy sz gx gy gz"]
//                   [--rounds 5] [--fraction 0.01] [--boulder 2] [--seed 19]
//                   [--variants random,path] [--raise-only 0] [--diagnose 0] [--dir /tmp]
//
// The query defaults to the first line of <map without .bt>.queries. M' is made untimed in a
// forked child with liboctomap (so the parent's peak RSS is the pipelines' alone): of the grid's
// 8^3 blocks that hold a known cell ("mapped"), a fraction is chosen; in each, a boulder-sized
// cube (side --boulder cells, from a random known cell of the block, clipped to the block) has
// its free cells made occupied when that cell is free, or its occupied cells made free (a hole
// in the wall) when it is occupied (--raise-only 1: boulders only, so no cost drops). Known cells
// stay known, so the bounding box is kept. Blocks within one block of the start's or the goal's
// are never chosen. Variants: "random" chooses among all mapped blocks; "path" among the mapped
// blocks within one block of a block that M's path crosses. The set-up checks that M', decoded
// from the body and read from the file, is M with exactly these changes.
#include <octomap/OcTree.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <unordered_set>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/io/octomap_message.hpp"
#include "dsp/planner.hpp"
#include "quantile.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

long max_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "dsp_map_message: %s\n", what.c_str());
  std::exit(2);
}

dsp::OccupancyGrid read_or_fail(const std::string& path) {
  dsp::io::Result<dsp::OccupancyGrid> r = dsp::io::read_map(path);
  if (!r.ok())
    fail(r.error());
  return std::move(r.value());
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    fail("cannot read " + path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct CellChange {
  dsp::Cell cell;
  dsp::CellState state;
};

/// One changed map: how its blocks were chosen, its cell changes, and the files made from them.
struct Variant {
  std::string name;
  std::size_t candidates = 0;  // blocks it could choose from
  std::size_t blocks = 0;      // blocks chosen
  std::vector<CellChange> changes;
  std::string bt_path;  // M' as a .bt file (read by A)
  std::string body;     // M' as a message body (decoded by B)
};

/// The mapped blocks of `grid` (holding a known cell), by block index.
std::vector<std::size_t> mapped_blocks(const dsp::OccupancyGrid& grid) {
  const dsp::BlockArray<dsp::CellState>& ba = grid.blocks();
  std::vector<std::size_t> out;
  for (std::size_t b = 0; b < ba.block_count(); ++b) {
    const dsp::CellState* d = ba.block_data(b);
    if (ba.uniform(b)) {
      if (d[0] != dsp::CellState::unknown)
        out.push_back(b);
      continue;
    }
    for (std::size_t o = 0; o < ba.block_cells(); ++o) {
      if (d[o] != dsp::CellState::unknown) {
        out.push_back(b);
        break;
      }
    }
  }
  return out;
}

struct BlockCoord {
  std::int32_t x, y, z;
};

BlockCoord block_coord(const dsp::OccupancyGrid& grid, std::size_t b) {
  const auto& ba = grid.blocks();
  const auto nx = static_cast<std::size_t>(ba.blocks_x());
  const auto ny = static_cast<std::size_t>(ba.blocks_y());
  return {static_cast<std::int32_t>(b % nx), static_cast<std::int32_t>((b / nx) % ny),
          static_cast<std::int32_t>(b / (nx * ny))};
}

bool near_block(const BlockCoord& a, const BlockCoord& b, std::int32_t d) {
  return std::abs(a.x - b.x) <= d && std::abs(a.y - b.y) <= d && std::abs(a.z - b.z) <= d;
}

/// The boulders (or holes) of `chosen` blocks, as cell changes.
/// The first `want` blocks of `pool` that can take a change (with `raise_only`, those holding a
/// free cell) get one; returns how many did.
std::size_t changes_in(const dsp::OccupancyGrid& grid, const std::vector<std::size_t>& pool,
                       std::size_t want, std::int32_t side, bool raise_only, std::mt19937_64& rng,
                       std::vector<CellChange>& out) {
  const auto& ba = grid.blocks();
  const dsp::GridGeometry& geo = grid.geometry();
  const std::int32_t wx = 1 << ba.bits_x(), wy = 1 << ba.bits_y(), wz = 1 << ba.bits_z();
  std::size_t used = 0;
  for (const std::size_t b : pool) {
    if (used == want)
      break;
    const BlockCoord k = block_coord(grid, b);
    const dsp::Cell lo{k.x * wx, k.y * wy, k.z * wz};
    const dsp::Cell hi{std::min(geo.size_x, lo.x + wx) - 1, std::min(geo.size_y, lo.y + wy) - 1,
                       std::min(geo.size_z, lo.z + wz) - 1};
    std::vector<dsp::Cell> known;
    for (std::int32_t z = lo.z; z <= hi.z; ++z)
      for (std::int32_t y = lo.y; y <= hi.y; ++y)
        for (std::int32_t x = lo.x; x <= hi.x; ++x)
          if (grid.at({x, y, z}) == dsp::CellState::free ||
              (!raise_only && grid.at({x, y, z}) == dsp::CellState::occupied))
            known.push_back({x, y, z});
    if (known.empty())
      continue;
    ++used;
    const dsp::Cell c = known[std::uniform_int_distribution<std::size_t>(0, known.size() - 1)(rng)];
    const dsp::CellState from = grid.at(c);
    const dsp::CellState to =
        from == dsp::CellState::free ? dsp::CellState::occupied : dsp::CellState::free;
    for (std::int32_t z = c.z; z <= std::min(hi.z, c.z + side - 1); ++z)
      for (std::int32_t y = c.y; y <= std::min(hi.y, c.y + side - 1); ++y)
        for (std::int32_t x = c.x; x <= std::min(hi.x, c.x + side - 1); ++x)
          if (grid.at({x, y, z}) == from)
            out.push_back({{x, y, z}, to});
  }
  return used;
}

/// In a forked child (liboctomap's tree stays out of the parent's RSS): the tree of `bt`, each
/// variant's changes applied to a fresh copy, written as `bt_path` and as a message body file.
/// Returns the child's peak RSS in MB.
long write_variants(const std::string& bt, const dsp::GridGeometry& geo,
                    const std::vector<Variant>& variants, const std::vector<std::string>& bodies) {
  std::fflush(stdout);  // liboctomap's std::endl in the child would flush the parent's buffer
  const pid_t pid = fork();
  if (pid < 0)
    fail("fork failed");
  if (pid == 0) {
    // liboctomap reports its reads on std::cout and std::cerr; failures are the exit status.
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr))
      _exit(6);
    for (std::size_t v = 0; v < variants.size(); ++v) {
      octomap::OcTree tree(0.1);
      if (!tree.readBinary(bt))
        _exit(3);
      for (const CellChange& ch : variants[v].changes) {
        const dsp::Point w = geo.to_world(ch.cell);
        const octomap::OcTreeKey key = tree.coordToKey(octomap::point3d(
            static_cast<float>(w.x), static_cast<float>(w.y), static_cast<float>(w.z)));
        tree.setNodeValue(key,
                          ch.state == dsp::CellState::occupied ? tree.getClampingThresMaxLog()
                                                               : tree.getClampingThresMinLog(),
                          true);
      }
      tree.updateInnerOccupancy();
      tree.toMaxLikelihood();
      tree.prune();
      if (!tree.writeBinary(variants[v].bt_path))
        _exit(4);
      std::ofstream body(bodies[v], std::ios::binary);
      if (!body || !tree.writeBinaryData(body) || !body.flush())
        _exit(5);
    }
    _exit(0);
  }
  int status = 0;
  rusage u{};
  if (wait4(pid, &status, 0, &u) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    fail("the child writing the changed trees failed (status " + std::to_string(status) + ")");
  return u.ru_maxrss / 1024;
}

struct Times {
  std::vector<double> read, build, plan, total;        // A: read, set_map, plan
  std::vector<double> decode, update, replan, btotal;  // B: decode, update_map, plan
  std::vector<double> setup;                           // B's untimed set-up (set_map + plan on M)
  std::vector<std::uint64_t> a_exp, b_exp;
  std::vector<double> cupdate, creplan;  // C (--diagnose): update_cells, plan
  std::vector<std::uint64_t> c_exp;
};

std::string stats_string(const dsp::SearchStats& st) {
  return std::to_string(st.expansions) + " exp, fresh_wins " + std::to_string(st.fresh_wins) +
         ", forward_wins " + std::to_string(st.forward_wins) + ", safety " +
         std::to_string(st.safety_restarts);
}

double med(const std::vector<double>& v) {
  return dsp::bench::quantile(v, 0.5);
}

std::uint64_t med(const std::vector<std::uint64_t>& v) {
  std::vector<std::uint64_t> s = v;
  std::sort(s.begin(), s.end());
  return s.empty() ? 0 : s[s.size() / 2];
}

bool same_cost(const dsp::PlanResult& a, const dsp::PlanResult& b) {
  if (a.status != b.status)
    return false;
  if (!a.ok())
    return true;
  return std::abs(a.cost - b.cost) <= 1e-9 * std::max(std::abs(a.cost), 1.0);
}

}  // namespace

int main(int argc, char** argv) {
  std::string map = "build/mines/mine_0.2.bt";
  std::string query;
  std::string variant_names = "random,path";
  std::string dir = "/tmp";
  int rounds = 5;
  double fraction = 0.01;
  std::int32_t boulder = 2;
  std::uint64_t seed = 19;
  bool raise_only = false;  // --raise-only 1: boulders only (no holes: no cost drops)
  bool diagnose = false;    // --diagnose 1: also C, the same changes through update_cells
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const char* v = argv[i + 1];
    if (k == "--map")
      map = v;
    else if (k == "--query")
      query = v;
    else if (k == "--rounds")
      rounds = std::atoi(v);
    else if (k == "--fraction")
      fraction = std::atof(v);
    else if (k == "--boulder")
      boulder = std::atoi(v);
    else if (k == "--seed")
      seed = std::strtoull(v, nullptr, 10);
    else if (k == "--variants")
      variant_names = v;
    else if (k == "--dir")
      dir = v;
    else if (k == "--raise-only")
      raise_only = std::atoi(v) != 0;
    else if (k == "--diagnose")
      diagnose = std::atoi(v) != 0;
    else
      fail("unknown option " + k);
  }
  if (query.empty()) {
    const std::string qpath = map.substr(0, map.size() - 3) + ".queries";
    std::ifstream in(qpath);
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line[0] != '#') {
        query = line;
        break;
      }
    }
    if (query.empty())
      fail("no --query and no query in " + qpath);
  }
  dsp::Cell start{}, goal{};
  {
    std::istringstream q(query);
    if (!(q >> start.x >> start.y >> start.z >> goal.x >> goal.y >> goal.z))
      fail("bad query: " + query);
  }
  std::printf("map %s, query %s -> %s, %d rounds, load: ", map.c_str(),
              dsp::to_string(start, true).c_str(), dsp::to_string(goal, true).c_str(), rounds);
  std::fflush(stdout);
  (void)std::system("cut -d' ' -f1-3 /proc/loadavg");

  // ---- set-up (untimed): M, its path, the changes, M' as files and message bodies ----
  const dsp::OccupancyGrid m = read_or_fail(map);
  const dsp::GridGeometry geo = m.geometry();
  std::vector<dsp::Cell> path_m;
  double cost_m = 0.0;
  {
    dsp::Planner p;
    if (p.set_map(m) != dsp::Status::ok)
      fail("set_map on M failed");
    const dsp::PlanResult r = p.plan(start, goal);
    if (!r.ok())
      fail("no path on M: " + std::string(dsp::to_string(r.status)));
    path_m = r.cells;
    cost_m = r.cost;
    std::printf("first plan on M: %.3f s, %s\n", r.stats.elapsed_s, stats_string(r.stats).c_str());
  }
  const std::vector<std::size_t> mapped = mapped_blocks(m);
  const auto want =
      static_cast<std::size_t>(std::llround(fraction * static_cast<double>(mapped.size())));
  std::printf("grid %s (%zu cells), %zu of %zu blocks mapped; M's path: %zu cells, cost %.6f\n",
              dsp::size_string(geo).c_str(), m.size(), mapped.size(), m.blocks().block_count(),
              path_m.size(), cost_m);
  const auto& ba = m.blocks();
  const BlockCoord sb = block_coord(m, ba.block_of(start.x, start.y, start.z));
  const BlockCoord gb = block_coord(m, ba.block_of(goal.x, goal.y, goal.z));
  std::unordered_set<std::size_t> path_blocks;
  for (const dsp::Cell& c : path_m)
    path_blocks.insert(ba.block_of(c.x, c.y, c.z));
  std::vector<BlockCoord> path_coords;
  for (const std::size_t b : path_blocks)
    path_coords.push_back(block_coord(m, b));

  std::vector<Variant> variants;
  std::vector<std::string> bodies;
  std::mt19937_64 rng(seed);
  for (std::size_t pos = 0; pos <= variant_names.size();) {
    const std::size_t end = std::min(variant_names.find(',', pos), variant_names.size());
    Variant v;
    v.name = variant_names.substr(pos, end - pos);
    pos = end + 1;
    if (v.name != "random" && v.name != "path")
      fail("unknown variant " + v.name);
    std::vector<std::size_t> pool;
    for (const std::size_t b : mapped) {
      const BlockCoord k = block_coord(m, b);
      if (near_block(k, sb, 1) || near_block(k, gb, 1))
        continue;
      if (v.name == "path") {
        bool near = false;
        for (std::int32_t dz = -1; dz <= 1 && !near; ++dz)
          for (std::int32_t dy = -1; dy <= 1 && !near; ++dy)
            for (std::int32_t dx = -1; dx <= 1 && !near; ++dx) {
              const BlockCoord n{k.x + dx, k.y + dy, k.z + dz};
              if (n.x >= 0 && n.y >= 0 && n.z >= 0 && n.x < ba.blocks_x() && n.y < ba.blocks_y() &&
                  n.z < ba.blocks_z())
                near = path_blocks.count(ba.block_index(n.x, n.y, n.z)) != 0;
            }
        if (!near)
          continue;
      }
      pool.push_back(b);
    }
    v.candidates = pool.size();
    std::shuffle(pool.begin(), pool.end(), rng);
    v.blocks = changes_in(m, pool, want, boulder, raise_only, rng, v.changes);
    v.bt_path = dir + "/dsp_map_message." + std::to_string(getpid()) + "." + v.name + ".bt";
    bodies.push_back(v.bt_path + ".body");
    variants.push_back(std::move(v));
  }
  const long child_rss = write_variants(map, geo, variants, bodies);
  for (std::size_t i = 0; i < variants.size(); ++i) {
    Variant& v = variants[i];
    v.body = slurp(bodies[i]);
    std::remove(bodies[i].c_str());
    // M' as the decoder sees it must be M with exactly these changes, in M's box.
    dsp::OccupancyGrid expect = m;
    std::size_t to_occ = 0, to_free = 0;
    for (const CellChange& ch : v.changes) {
      expect.set(ch.cell, ch.state);
      ++(ch.state == dsp::CellState::occupied ? to_occ : to_free);
    }
    const dsp::io::Result<dsp::OccupancyGrid> decoded =
        dsp::io::decode_octomap_message({"OcTree", geo.resolution_m, true, v.body}, "check");
    if (!decoded.ok())
      fail(decoded.error());
    if (!(decoded.value() == expect) || !(read_or_fail(v.bt_path) == expect))
      fail(v.name + ": M' is not M with the chosen changes (or its box moved)");
    std::printf(
        "variant %s: %zu of %zu candidate blocks changed (%.2f%% of the mapped blocks), %zu cells "
        "(%zu free->occupied, %zu occupied->free); M'.bt %zu bytes, message body %zu bytes\n",
        v.name.c_str(), v.blocks, v.candidates,
        100.0 * static_cast<double>(v.blocks) / static_cast<double>(mapped.size()),
        v.changes.size(), to_occ, to_free, static_cast<std::size_t>(slurp(v.bt_path).size()),
        v.body.size());
  }
  std::printf("set-up done: parent peak RSS %ld MB, liboctomap child %ld MB\n", max_rss_mb(),
              child_rss);
  std::fflush(stdout);

  // ---- the rounds: A then B per variant, the order of A and B alternating ----
  std::vector<Times> times(variants.size());
  bool mismatch = false;
  for (int round = 0; round < rounds; ++round) {
    for (std::size_t vi = 0; vi < variants.size(); ++vi) {
      const Variant& v = variants[vi];
      Times& t = times[vi];
      dsp::PlanResult fresh, repl;
      const auto run_a = [&] {
        auto t0 = Clock::now();
        dsp::OccupancyGrid g = read_or_fail(v.bt_path);
        const double rd = seconds_since(t0);
        dsp::Planner p;
        t0 = Clock::now();
        if (p.set_map(std::move(g)) != dsp::Status::ok)
          fail("set_map on M' failed");
        const double bd = seconds_since(t0);
        t0 = Clock::now();
        fresh = p.plan(start, goal);
        const double pl = seconds_since(t0);
        t.read.push_back(rd);
        t.build.push_back(bd);
        t.plan.push_back(pl);
        t.total.push_back(rd + bd + pl);
        t.a_exp.push_back(fresh.stats.expansions);
      };
      const auto run_b = [&] {
        auto t0 = Clock::now();
        dsp::Planner p;
        if (p.set_map(m) != dsp::Status::ok || !p.plan(start, goal).ok())
          fail("set-up on M failed");
        t.setup.push_back(seconds_since(t0));
        t0 = Clock::now();
        dsp::io::Result<dsp::OccupancyGrid> g =
            dsp::io::decode_octomap_message({"OcTree", geo.resolution_m, true, v.body}, "message");
        if (!g.ok())
          fail(g.error());
        const double dc = seconds_since(t0);
        t0 = Clock::now();
        if (p.update_map(std::move(g.value())) != dsp::Status::ok)
          fail("update_map failed");
        const double up = seconds_since(t0);
        t0 = Clock::now();
        repl = p.plan();
        const double pl = seconds_since(t0);
        t.decode.push_back(dc);
        t.update.push_back(up);
        t.replan.push_back(pl);
        t.btotal.push_back(dc + up + pl);
        t.b_exp.push_back(repl.stats.expansions);
      };
      if ((round + static_cast<int>(vi)) % 2 == 0) {
        run_a();
        run_b();
      } else {
        run_b();
        run_a();
      }
      std::string c_line;
      if (diagnose) {
        // C: the same changes as cell updates (no decode, no compare) on a planner set up as B's.
        dsp::Planner p;
        if (p.set_map(m) != dsp::Status::ok || !p.plan(start, goal).ok())
          fail("set-up on M failed");
        std::vector<dsp::CellUpdate> ups;
        for (const CellChange& ch : v.changes)
          ups.push_back({ch.cell, ch.state});
        auto t0 = Clock::now();
        if (p.update_cells(ups) != dsp::Status::ok)
          fail("update_cells failed");
        const double up = seconds_since(t0);
        t0 = Clock::now();
        const dsp::PlanResult rc = p.plan();
        const double pl = seconds_since(t0);
        t.cupdate.push_back(up);
        t.creplan.push_back(pl);
        t.c_exp.push_back(rc.stats.expansions);
        const bool same_c = same_cost(fresh, rc);
        mismatch = mismatch || !same_c;
        char buf[256];
        std::snprintf(buf, sizeof buf, "\n    C update_cells %.4f s, plan %.4f s (%s) cost %.9f %s",
                      up, pl, stats_string(rc.stats).c_str(), rc.cost, same_c ? "equal" : "DIFFER");
        c_line = buf;
      }
      const bool same = same_cost(fresh, repl);
      mismatch = mismatch || !same;
      std::printf(
          "round %d %-6s A %.3f s (read %.3f, set_map %.3f, plan %.3f, %llu exp) | B %.4f s "
          "(decode %.4f, update_map %.4f, plan %.4f: %s) | cost fresh %.9f, message "
          "%.9f %s%s\n",
          round + 1, v.name.c_str(), t.total.back(), t.read.back(), t.build.back(), t.plan.back(),
          static_cast<unsigned long long>(t.a_exp.back()), t.btotal.back(), t.decode.back(),
          t.update.back(), t.replan.back(), stats_string(repl.stats).c_str(), fresh.cost, repl.cost,
          same ? "equal" : "DIFFER", c_line.c_str());
      std::fflush(stdout);
    }
  }

  std::printf("\nmedians of %d rounds (s); M's cost %.6f\n", rounds, cost_m);
  std::printf(
      "| variant | A: read | set_map | plan | A total | B: decode | update_map | plan | "
      "B total | B / A | A exp | B exp |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (std::size_t vi = 0; vi < variants.size(); ++vi) {
    const Times& t = times[vi];
    std::vector<double> ratio;
    for (std::size_t i = 0; i < t.total.size(); ++i)
      ratio.push_back(t.btotal[i] / t.total[i]);
    std::printf(
        "| %s | %.3f | %.3f | %.3f | %.3f | %.4f | %.4f | %.4f | %.4f | %.4f (1/%.1f) | "
        "%llu | %llu |\n",
        variants[vi].name.c_str(), med(t.read), med(t.build), med(t.plan), med(t.total),
        med(t.decode), med(t.update), med(t.replan), med(t.btotal), med(ratio), 1.0 / med(ratio),
        static_cast<unsigned long long>(med(t.a_exp)),
        static_cast<unsigned long long>(med(t.b_exp)));
  }
  if (diagnose) {
    std::printf(
        "\nC, the same changes through update_cells (medians, s)\n| variant | update_cells | "
        "plan | C total | C exp |\n|---|---|---|---|---|\n");
    for (std::size_t vi = 0; vi < variants.size(); ++vi) {
      const Times& t = times[vi];
      std::printf("| %s | %.4f | %.4f | %.4f | %llu |\n", variants[vi].name.c_str(), med(t.cupdate),
                  med(t.creplan), med(t.cupdate) + med(t.creplan),
                  static_cast<unsigned long long>(med(t.c_exp)));
    }
  }
  for (const Variant& v : variants)
    std::remove(v.bt_path.c_str());
  std::printf("peak RSS of this process (the liboctomap child excluded): %ld MB\n", max_rss_mb());
  if (mismatch) {
    std::printf("FAIL: a message replan's cost differs from the fresh planner's on M'\n");
    return 1;
  }
  std::printf("every message replan's cost equals the fresh planner's on M' (1e-9 relative)\n");
  return 0;
}
