// flotilla-monitor: the monitor of a run as a program of its own (what
// `flotilla run --dashboard` starts beside the run); the same options as
// `flotilla monitor`. Exit codes: 0 stopped (SIGINT or SIGTERM), 2 bad
// input or the address taken.
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "deploy/io/exit_code.h"
#include "deploy/cli/monitor_command.h"

int main(int argc, char** argv) {
  using namespace flotilla::deploy;
  CLI::App app{"flotilla-monitor: the live dashboard of a flotilla run"};
  MonitorArgs args;
  AddMonitorOptions(app, args);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "Log level (stderr)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  auto logger = spdlog::stderr_logger_mt("monitor");
  logger->set_level(spdlog::level::from_str(log_level));
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%l] %v");
  spdlog::set_default_logger(logger);
  return RunMonitorCommand(args, std::cout, std::cerr);
}
