// Shared pieces of the `dsp` program: the usage-error convention, argument parsers and the
// subcommand registry. Every subcommand lives in its own <name>_command.cpp.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "dsp/dsp.hpp"

namespace dsp::cli {

/// A bad argument or unreadable input: reported as one line "dsp: <message>" on stderr, exit
/// status 2.
struct UsageError {
  std::string message;
};

/// A registered subcommand: `run` is called when `app` was the parsed subcommand.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command add_plan_command(CLI::App& parent);
Command add_info_command(CLI::App& parent);
Command add_render_command(CLI::App& parent);    // render_command.cpp
Command add_simulate_command(CLI::App& parent);  // simulate_command.cpp

/// The cost-model flags shared by the subcommands that plan.
struct CostOptions {
  double free_cost = CostParams{}.free_cost;
  double unknown_cost = CostParams{}.unknown_cost;
  std::int32_t risk_radius = CostParams{}.risk_radius_cells;
  std::string risk_formula = "released";
};
/// Adds --free-cost, --unknown-cost, --risk-radius and --risk-formula to `app`.
void add_cost_options(CLI::App& app, CostOptions& o);
/// The validated parameters; throws UsageError naming the bad flag.
[[nodiscard]] CostParams to_params(const CostOptions& o);

/// "X,Y" or "X,Y,Z" as numbers (finite); throws UsageError.
[[nodiscard]] std::vector<double> parse_numbers(const std::string& text, const std::string& flag);
/// Integer cell indices; a 3D map needs all three.
[[nodiscard]] Cell parse_cell(const std::string& text, const std::string& flag, bool three_d);
/// A world point (metres) to its cell; a point outside the map is a UsageError naming the extent.
[[nodiscard]] Cell parse_world(const std::string& text, const std::string& flag,
                               const GridGeometry& geo);
/// Throws UsageError unless `cell` lies in the map; the message gives the map's size.
void require_inside(const Cell& cell, const std::string& flag, const GridGeometry& geo);
[[nodiscard]] RiskFormula parse_formula(const std::string& s);
/// "(x,y)" or "(x,y,z)".
[[nodiscard]] std::string cell_text(const Cell& c, bool three_d);

}  // namespace dsp::cli
