// `flotilla replay RECORDING`: the dashboard served from a recording, with
// a timeline (play, pause, speed, seek, step, next fault); it says first
// what a recording cut short has lost.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <ostream>
#include <string>

namespace flotilla::deploy {

struct ReplayArgs {
  std::string recording;
  std::string listen = "127.0.0.1:8351";
  bool require_token = false;
  double speed = 0;  // 0: the run's own real-time factor
  bool paused = false;
  std::string web_root;
  std::optional<uint32_t> publish;  // re-publish on this DDS domain, as if live
  std::string dds_config;
};

CLI::App* AddReplayCommand(CLI::App& app, ReplayArgs& args);
int RunReplay(const ReplayArgs& args, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
