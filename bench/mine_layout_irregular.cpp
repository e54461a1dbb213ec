// The irregular layout of dsp_mine_gen (bench/mine_layout.hpp): not written yet.
#include "mine_layout.hpp"

#include <cstdio>
#include <cstdlib>

namespace dsp_mine {

MineLayout irregular_layout(const MineParams&) {
  std::fprintf(stderr, "dsp_mine_gen: --layout irregular: not implemented yet\n");
  std::exit(2);
}

}  // namespace dsp_mine
