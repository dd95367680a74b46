#include "deploy/cli/process_main.h"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <stdlib.h>

#include <filesystem>

namespace flotilla::deploy {

void AddProcessOptions(CLI::App& app, ProcessArgs& a, bool agent) {
  app.add_option("--plan", a.plan_path, "The run plan (plan.textproto in the run folder, written by flotilla run)")
      ->required();
  app.add_option("--log-level", a.log_level, "Log level (stderr)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.add_option("--dds-config", a.dds_config, "Cyclone DDS configuration file (default: CYCLONEDDS_URI as set)");
  if (agent) app.add_option("--host", a.host, "Which block of robots this process hosts (0-based)")->capture_default_str();
  if (agent) {
    app.add_flag("--restarted", a.restarted,
                 "Started again after its process died (swarm.restart \"fresh\"): a kill of the schedule already past "
                 "is the one before");
  }
  if (!agent) app.add_option("--world", a.world, "well-mixed or tank (default: the plan's)");
}

void SetUpProcess(const ProcessArgs& a, const std::string& name) {
  auto logger = spdlog::stderr_logger_mt(name);
  logger->set_level(spdlog::level::from_str(a.log_level));
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%l] %v");
  spdlog::set_default_logger(logger);
  if (!a.dds_config.empty()) {
    setenv("CYCLONEDDS_URI", ("file://" + std::filesystem::absolute(a.dds_config).string()).c_str(), 1);
  }
}

}  // namespace flotilla::deploy
