// `flotilla sim`: ensembles of the microscopic model from a scenario file or
// flags, with CSV, summary, SVG and JSON outputs.
#pragma once

#include <CLI/CLI.hpp>

#include <ostream>
#include <string>

#include "deploy/io/scenario_io.h"

namespace flotilla::deploy {

struct SimArgs {
  std::string scenario_path;
  SimOverrides overrides;
  std::string csv_path;
  std::string svg_path;
  std::string history_path;  // agent level: write every run's history here
  std::string sweep;         // agent level: "link.delay=0,0.1,0.5" and the like
  std::string record_path;   // agent level: record run 0 (of the first ruleset) as MCAP
  std::string format = "text";
};

CLI::App* AddSimCommand(CLI::App& app, SimArgs& args);
int RunSim(const SimArgs& args, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
