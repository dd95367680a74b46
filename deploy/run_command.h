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

inline constexpr int kDefaultDashboardPort = 8350;

struct RunArgs {
  std::string scenario_path;
  SimOverrides overrides;
  std::string out_dir;       // the run folder; default runs/<name>-<time>
  std::string dds_config;    // default: cyclonedds.xml beside the programs
  std::string log_level = "info";  // of the world and agent processes
  std::string format = "text";
  double wall_limit_s = 0;   // stop the run after this many wall seconds (0: none)
  bool dashboard = false;    // start flotilla-monitor with the run
  int dashboard_port = kDefaultDashboardPort;  // its port (the default: any free one if taken); 0 any free one
  std::string dashboard_flag;  // --dashboard=PORT as given (CLI11 reads a flag's 0 as false): parsed into dashboard_port
  bool require_token = false;  // the dashboard asks for its token even on loopback
  bool record = true;        // recording.mcap in the run folder
  bool record_links = false;
  std::string sweep;         // a study: KEY=V1,V2,... (deploy/run_study.h)
  bool compare_agents = false;  // a study: the agent level's figures beside each value's
  bool resume = false;       // a study: keep the runs an earlier one left in out_dir under the same plan
  std::string hosts_path;    // over several hosts (deploy/hosts_io.h); empty: this one, on loopback
};

CLI::App* AddRunCommand(CLI::App& app, RunArgs& args);
// `flotilla run`: one run, or a study (deploy/run_study.h); its exit code.
int RunRun(const RunArgs& args, std::ostream& out, std::ostream& err);

// The scenario with the command line's overrides, as a run resolves it
// (over several hosts, with hub discovery).
StatusOr<SimSetup> LoadRunSetup(const RunArgs& args);

// One run's outcome: its exit code, and whether Ctrl-C (or SIGTERM) came,
// while it ran or while its dashboard was held open after it (which leaves
// the code as the run made it).
struct RunOutcome {
  int code = 0;
  bool interrupted = false;
};
// One run of `setup` (loaded by LoadRunSetup from `args`); says nothing of
// the setup's warnings (RunRun says them once).
RunOutcome RunOnce(const RunArgs& args, const SimSetup& setup, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
