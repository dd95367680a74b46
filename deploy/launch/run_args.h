// What one `flotilla run` is asked to do, as its command line gives it
// (deploy/cli/run_command.h declares the flags): the scenario and its
// overrides, the run folder, the dashboard, the recording, the hosts, and a
// study's sweep.
#pragma once

#include <string>
#include <vector>

#include "deploy/io/scenario_io.h"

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
  std::string sweep;         // a study: KEY=V1,V2,... (deploy/study/run_study.h)
  bool compare_agents = false;  // a study: the agent level's figures beside each value's
  bool resume = false;       // a study: keep the runs an earlier one left in out_dir under the same plan
  int jobs = 0;              // a study: runs at once (0: one a core, as the host allows; deploy/study/side_by_side.h)
  std::string hosts_path;    // over several hosts (deploy/io/hosts_io.h); empty: this one, on loopback
  bool slurm = false;        // a study as a Slurm job array (deploy/study/slurm_study.h)
  std::vector<std::string> sbatch_options;  // its extra #SBATCH lines (--sbatch)
  int slurm_task = -1;       // run task N of a study's job array (its script gives --slurm-task)
  std::vector<std::string> command_line;  // flotilla's arguments as given: a job array's task repeats them
};

}  // namespace flotilla::deploy
