// `flotilla monitor RUN_FOLDER | --domain D` and the flotilla-monitor
// program: the monitor (monitor/monitor.h) on a run's DDS domain, serving
// the dashboard. A run folder gives the run (its plan) and its DDS
// configuration; a bare domain waits for any run there and learns it from
// the bus. `flotilla run --dashboard` starts flotilla-monitor beside the
// run; when listening, the monitor writes its URL to monitor.url in the
// run folder.
#pragma once

#include <CLI/CLI.hpp>

#include <atomic>
#include <optional>
#include <ostream>
#include <string>


namespace flotilla::deploy {

struct MonitorArgs {
  std::string run_dir;
  std::optional<uint32_t> domain;
  std::string listen = "127.0.0.1:8350";
  std::string token;          // default: generated when one is required
  bool require_token = false;
  bool read_only = false;     // no run controls
  double frame_rate_hz = 30;
  std::string web_root;
  std::string dds_config;
  std::string record;         // record the run into this MCAP file
  bool record_links = false;
  bool no_web = false;        // record only
  std::string control_key;    // the run's control key file (default: the run folder's control.key)
};

CLI::App* AddMonitorCommand(CLI::App& app, MonitorArgs& args);
void AddMonitorOptions(CLI::App& cmd, MonitorArgs& args);
int RunMonitorCommand(const MonitorArgs& args, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
