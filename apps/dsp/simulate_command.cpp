// placeholder: being written
#include "cli.hpp"

namespace dsp::cli {
Command add_simulate_command(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand("simulate", "(not yet available)");
  return Command{app, [] { return 2; }};
}
}  // namespace dsp::cli
