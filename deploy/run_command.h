// `flotilla run`: a scenario as a swarm of processes. Resolves the scenario
// into a plan, leases a DDS domain, makes a run folder, starts flotilla-world
// and the flotilla-agent processes, shows progress, stops every process
// cleanly (also on Ctrl-C or SIGTERM), and writes summary.json. With a
// hosts file, the agents run on several hosts: started over ssh by each
// host's supervisor (deploy/host_command.h), their files collected into
// the one run folder at the end.
#pragma once

#include <CLI/CLI.hpp>

#include <ostream>
#include <string>

#include "deploy/scenario_io.h"

namespace flotilla::deploy {

struct RunArgs {
  std::string scenario_path;
  SimOverrides overrides;
  std::string out_dir;       // the run folder; default runs/<name>-<time>
  std::string dds_config;    // default: cyclonedds.xml beside the programs
  std::string log_level = "info";  // of the world and agent processes
  std::string format = "text";
  double wall_limit_s = 0;   // stop the run after this many wall seconds (0: none)
  bool dashboard = false;    // start flotilla-monitor with the run
  std::string dashboard_port = "8350";  // its port: a number; 0 for any free one
  bool record = true;        // recording.mcap in the run folder
  bool record_links = false;
  std::string sweep;         // a study: KEY=V1,V2,... (deploy/run_study.h)
  bool compare_agents = false;  // a study: the agent level's figures beside each value's
  bool resume = false;       // a study: keep the runs an earlier one left in out_dir under the same plan
  std::string hosts_path;    // over several hosts (deploy/hosts_io.h); empty: this one, on loopback
};

CLI::App* AddRunCommand(CLI::App& app, RunArgs& args);
int RunRun(const RunArgs& args, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
