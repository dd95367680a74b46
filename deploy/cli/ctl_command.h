// `flotilla ctl RUN_FOLDER ACTION`: acts on a running swarm from the
// command line, signed with the run's control key as the dashboard's
// controls are: an intervention now (link, restore-link, kill; the same
// vocabulary as a schedule, docs/interventions.md), or pause, resume,
// stop and a new real-time factor. It says what the world did and when.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <ostream>
#include <string>

namespace flotilla::deploy {

struct CtlArgs {
  std::string run_dir;
  std::string action;  // link | restore-link | kill | pause | resume | stop | rtf
  std::string robots;
  std::optional<std::string> delay;
  std::optional<double> loss, duplication, reordering, rate_hz;
  double factor = 0;   // rtf
  double wait_s = 10;  // wall seconds for the world to answer
  std::string dds_config;
};

CLI::App* AddCtlCommand(CLI::App& app, CtlArgs& args);
int RunCtl(const CtlArgs& args, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
