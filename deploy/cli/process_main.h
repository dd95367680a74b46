// What flotilla-world and flotilla-agent share: their command line (a plan
// file, a log level, the DDS configuration) and logging set-up.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace flotilla::deploy {

struct ProcessArgs {
  std::string plan_path;
  std::string log_level = "info";
  std::string dds_config;  // a Cyclone DDS configuration file; empty: CYCLONEDDS_URI as set
  int host = 0;            // flotilla-agent: which block of robots
  bool restarted = false;  // flotilla-agent: started again (swarm.restart "fresh")
  std::string world;       // flotilla-world: overrides the plan's world
};

void AddProcessOptions(CLI::App& app, ProcessArgs& a, bool agent);
// Sets the logger (named `name`, to stderr) and CYCLONEDDS_URI.
void SetUpProcess(const ProcessArgs& a, const std::string& name);

}  // namespace flotilla::deploy
