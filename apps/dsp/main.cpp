// dsp: the command-line program. Argument parsing and printing only; planning lives in
// dsp::core and file formats in dsp::io. Each subcommand is in its own <name>_command.cpp.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"dsp: the D*+ risk-aware path planner (D* Lite on 2D and 3D occupancy maps)"};
  app.set_version_flag("--version", std::string("dsp ") + DSP_VERSION);
  app.require_subcommand(1);

  const std::vector<dsp::cli::Command> commands = {
      dsp::cli::add_plan_command(app),
      dsp::cli::add_info_command(app),
      dsp::cli::add_render_command(app),
      dsp::cli::add_simulate_command(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0)
      return app.exit(e);  // --help, --version
    std::cerr << "dsp: " << e.what() << " (run 'dsp --help' or 'dsp <command> --help')\n";
    return 2;
  }
  try {
    for (const dsp::cli::Command& c : commands) {
      if (c.app->parsed())
        return c.run();
    }
  } catch (const dsp::cli::UsageError& e) {
    std::cerr << "dsp: " << e.message << '\n';
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "dsp: out of memory\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "dsp: internal error: " << e.what() << '\n';
    return 3;
  }
  return 0;
}
