#include "deploy/cli/replay_command.h"

#include <spdlog/spdlog.h>
#include <stdlib.h>

#include <filesystem>

#include "deploy/cli/cli_checks.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/interrupt.h"
#include "deploy/cli/monitor_command.h"
#include "deploy/report/run_description.h"
#include "deploy/launch/program_dir.h"
#include "deploy/io/run_plan.h"
#include "deploy/report/run_summary.h"
#include "monitor/bus_publisher.h"
#include "monitor/mcap_reader.h"
#include "monitor/monitor.h"
#include "monitor/recording_history.h"
#include "monitor/replay.h"

namespace flotilla::deploy {

namespace fs = std::filesystem;

CLI::App* AddReplayCommand(CLI::App& app, ReplayArgs& a) {
  CLI::App* cmd = app.add_subcommand("replay", "Serve the dashboard from a recording (recording.mcap), with a timeline");
  cmd->add_option("recording", a.recording, "A run's recording (MCAP), or its run folder")->required();
  cmd->add_option("--listen", a.listen, "ADDR:PORT of the dashboard; 0 as the port takes any free one")
      ->capture_default_str();
  cmd->add_flag("--require-token", a.require_token, "Require the printed token even on loopback");
  cmd->add_option("--speed", a.speed, "Simulated seconds per wall second (default: the run's own factor)")
      ->check(Above(0));
  cmd->add_flag("--paused", a.paused, "Start paused at the beginning");
  cmd->add_option("--web-root", a.web_root, "Serve the page from this folder instead of the built-in one (development)");
  cmd->add_option("--publish", a.publish, "Also publish the replay on this DDS domain, as if live (any monitor or tool there sees it)")
      ->check(Within(0, 232));
  cmd->add_option("--dds-config", a.dds_config, "Cyclone DDS configuration for --publish (default: cyclonedds.xml beside flotilla)");
  return cmd;
}

namespace {

// The replay, and each batch it gives onto a DDS domain too.
class PublishingSource final : public monitor::Source {
 public:
  PublishingSource(std::shared_ptr<monitor::Source> inner, std::unique_ptr<monitor::BusPublisher> pub)
      : inner_(std::move(inner)), pub_(std::move(pub)) {}
  void Poll(int64_t timeout_ns, monitor::BusBatch& out) override {
    inner_->Poll(timeout_ns, out);
    pub_->Publish(out);
  }
  void Command(const nlohmann::json& c, uint32_t run_id) override { inner_->Command(c, run_id); }
  std::optional<monitor::TimelineState> timeline() const override { return inner_->timeline(); }

 private:
  std::shared_ptr<monitor::Source> inner_;
  std::unique_ptr<monitor::BusPublisher> pub_;
};

}  // namespace

int RunReplay(const ReplayArgs& a, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla replay: " << s.message() << "\n";
    return ExitCodeFor(s);
  };
  // A run folder stands for its recording, as `flotilla monitor` takes one.
  std::string path = a.recording;
  if (fs::is_directory(path)) {
    path = (fs::path(path) / "recording.mcap").string();
    if (!fs::exists(path)) {
      return fail(Status::NotFound(a.recording + ": a folder without a recording.mcap (was the run made with --no-record?)"));
    }
  }
  auto reader = monitor::McapReader::Open(path);
  if (!reader.ok()) return fail(reader.status());
  const monitor::McapIntegrity& in = (*reader)->integrity();
  const monitor::mcap::Statistics& st = (*reader)->statistics();
  if (!in.complete) {
    // Say what was lost, then replay what is there.
    out << "flotilla replay: " << path << ": " << in.what;
    if (in.bytes_lost > 0) out << "; the last " << in.bytes_lost << " bytes are lost";
    out << "; " << st.message_count << " messages up to " << Secs(static_cast<double>(st.message_end_time) * 1e-9)
        << " simulated are there\n";
  }
  auto plan = monitor::PlanOfRecording(**reader);
  if (!plan.ok()) return fail(plan.status().WithPrefix(path));
  auto loaded = CheckRunPlan(*plan, SourceMap(path + " (its run plan)", nullptr, nullptr));
  if (!loaded.ok()) return fail(loaded.status());
  auto desc = DescribeRun(*loaded);
  if (!desc.ok()) return fail(desc.status());
  desc->run_dir.clear();

  monitor::ReplayOptions ro;
  ro.speed = a.speed;
  ro.start_paused = a.paused;
  auto replay = monitor::Replay::Open(std::move(reader).value(), loaded->proto.real_time_factor(), ro);
  if (!replay.ok()) return fail(replay.status().WithPrefix(path));

  monitor::MonitorOptions o;
  std::shared_ptr<monitor::Source> source(std::move(replay).value());
  if (a.publish) {
    const fs::path dds = a.dds_config.empty() ? ProgramDir() / "cyclonedds.xml" : fs::path(a.dds_config);
    if (!fs::exists(dds)) return fail(Status::NotFound(dds.string() + ": no such DDS configuration"));
    setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(dds).string()).c_str(), 1);
    auto pub = monitor::BusPublisher::Create(*a.publish, desc->run_id, desc->plan, desc->robots_per_process);
    if (!pub.ok()) return fail(pub.status());
    source = std::make_shared<PublishingSource>(source, std::move(pub).value());
    out << "flotilla replay: publishing on DDS domain " << *a.publish << "\n";
  }
  o.run = std::move(desc).value();
  o.source = source;
  o.web_options.listen = a.listen;
  o.web_options.require_token = a.require_token;
  o.web_options.web_root = a.web_root;
  InterruptWatcher interrupt;  // before any thread
  auto m = monitor::Monitor::Start(std::move(o));
  if (!m.ok()) return fail(m.status());
  out << "flotilla replay: " << path << " (" << st.message_count << " messages, "
      << Secs(static_cast<double>(st.message_end_time) * 1e-9) << " simulated) at " << (*m)->url() << "\n"
      << std::flush;
  (*m)->Run(interrupt.interrupted());
  return kExitDone;
}

}  // namespace flotilla::deploy
