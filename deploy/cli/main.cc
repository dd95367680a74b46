// flotilla: one command line for synthesis, simulation, checking histories
// and swarms of processes. Exit codes: deploy/io/exit_code.h.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <iostream>

#include "deploy/cli/check_command.h"
#include "deploy/cli/cli_checks.h"
#include "deploy/io/exit_code.h"
#include "deploy/cli/flow_command.h"
#include "deploy/launch/host_command.h"
#include "deploy/cli/monitor_command.h"
#include "deploy/cli/replay_command.h"
#include "deploy/cli/ctl_command.h"
#include "deploy/cli/run_command.h"
#include "deploy/cli/sim_command.h"
#include "deploy/cli/synth_command.h"
#include "deploy/launch/version.h"

int main(int argc, char** argv) {
  using namespace flotilla::deploy;
  CLI::App app{"flotilla: programmable stochastic self-assembly of floating robotic modules", "flotilla"};
  app.require_subcommand(1);
  app.set_version_flag("--version", kFlotillaVersion);
  std::string log_level = "warn";
  app.add_option("--log-level", log_level, "Log level (stderr)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();

  SynthArgs synth_args;
  CLI::App* synth = AddSynthCommand(app, synth_args);
  SimArgs sim_args;
  CLI::App* sim = AddSimCommand(app, sim_args);
  CheckArgs check_args;
  CLI::App* check = AddCheckCommand(app, check_args);
  RunArgs run_args;
  run_args.command_line.assign(argv + 1, argv + argc);
  CLI::App* run = AddRunCommand(app, run_args);
  FlowArgs flow_args;
  CLI::App* flow = AddFlowCommand(app, flow_args);
  MonitorArgs monitor_args;
  CLI::App* monitor = AddMonitorCommand(app, monitor_args);
  ReplayArgs replay_args;
  CLI::App* replay = AddReplayCommand(app, replay_args);
  CtlArgs ctl_args;
  CLI::App* ctl = AddCtlCommand(app, ctl_args);
  HostArgs host_args;
  CLI::App* host = AddHostCommand(app, host_args);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ExtrasError& e) {
    app.exit(e);
    if (auto hint = SuggestFlag(app, e.what())) std::cerr << *hint << "\n";
    return kExitBadInput;
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  auto logger = spdlog::stderr_color_mt("flotilla");
  logger->set_level(spdlog::level::from_str(log_level));
  spdlog::set_default_logger(logger);

  if (*synth) return RunSynth(synth_args, std::cout, std::cerr);
  if (*sim) return RunSim(sim_args, std::cout, std::cerr);
  if (*check) return RunCheck(check_args, std::cout, std::cerr);
  if (*run) return RunRun(run_args, std::cout, std::cerr);
  if (*flow) return RunFlow(flow_args, std::cout, std::cerr);
  if (*monitor) return RunMonitorCommand(monitor_args, std::cout, std::cerr);
  if (*replay) return RunReplay(replay_args, std::cout, std::cerr);
  if (*ctl) return RunCtl(ctl_args, std::cout, std::cerr);
  if (*host) return RunHost(host_args, STDIN_FILENO, STDOUT_FILENO, std::cerr);
  return kExitBadInput;
}
