#include "deploy/cli/monitor_command.h"

#include <spdlog/spdlog.h>
#include <stdlib.h>

#include <filesystem>

#include "deploy/io/atomic_file.h"
#include "deploy/cli/cli_checks.h"
#include "deploy/launch/dds_config.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/interrupt.h"
#include "deploy/launch/program_dir.h"
#include "deploy/launch/run_security.h"
#include "deploy/io/run_plan.h"
#include "deploy/io/tank_io.h"
#include "deploy/report/run_description.h"
#include "idl/control_auth.h"
#include "monitor/monitor.h"
#include "monitor/recorder.h"

namespace flotilla::deploy {

namespace fs = std::filesystem;

void AddMonitorOptions(CLI::App& cmd, MonitorArgs& a) {
  cmd.add_option("run_folder", a.run_dir, "A run folder (flotilla run --out): its run, domain and DDS configuration");
  cmd.add_option("--domain", a.domain, "A DDS domain id: watch whatever run is there, learned from the bus")
      ->check(Within(0, 232));
  cmd.add_option("--listen", a.listen,
                 "ADDR:PORT of the dashboard; a port of 0 takes any free one. Off loopback a token is required")
      ->capture_default_str();
  cmd.add_flag("--require-token", a.require_token, "Require the printed token even on loopback");
  cmd.add_flag("--read-only", a.read_only, "Refuse the run controls (pause, resume, factor, stop)");
  cmd.add_option("--frame-rate", a.frame_rate_hz, "Scenes pushed to each browser per second, at most")
      ->check(Within(1, 120))
      ->capture_default_str();
  cmd.add_option("--web-root", a.web_root, "Serve the page from this folder instead of the built-in one (development)");
  cmd.add_option("--dds-config", a.dds_config, "Cyclone DDS configuration (default: the run folder's, or cyclonedds.xml beside flotilla)");
  cmd.add_option("--record", a.record, "Record the run (the first one heard) into this MCAP file as it goes");
  cmd.add_flag("--record-links", a.record_links, "Record every link message too (many)");
  cmd.add_flag("--no-web", a.no_web, "No dashboard: only record (with --record)");
  cmd.add_option("--control-key", a.control_key,
                 "The run's control key (control.key of its run folder, the default there): without it the "
                 "dashboard watches but cannot pause, resume, change the factor or stop the run");
}

CLI::App* AddMonitorCommand(CLI::App& app, MonitorArgs& a) {
  CLI::App* cmd = app.add_subcommand("monitor", "Watch a run live in the browser (a passive observer on its DDS domain)");
  AddMonitorOptions(*cmd, a);
  return cmd;
}

namespace {

// The run from its folder (its plan, and a secure run's monitor identity),
// or a bare domain to wait on.
Status RunOf(const MonitorArgs& a, monitor::MonitorOptions& o) {
  if (a.run_dir.empty()) {
    o.domain = *a.domain;
    return Status::Ok();
  }
  const fs::path plan_path = fs::path(a.run_dir) / "plan.textproto";
  if (!fs::exists(plan_path)) return Status::NotFound(a.run_dir + ": not a run folder (no plan.textproto)");
  auto plan = LoadRunPlan(plan_path.string());
  if (!plan.ok()) return plan.status();
  auto d = DescribeRun(*plan);
  if (!d.ok()) return d.status();
  o.domain = plan->proto.domain_id();
  o.run = std::move(d).value();
  auto security = PlannedSecurity(plan->proto, {SecureRole::kMonitor, 0});
  if (!security.ok()) return security.status();
  o.bus.security = *security;
  return Status::Ok();
}

// The DDS configurations to try in turn: under hub discovery the run
// folder has one for each observer's participant index.
StatusOr<std::vector<fs::path>> ConfigsOf(const MonitorArgs& a) {
  std::vector<fs::path> configs;
  if (!a.dds_config.empty()) {
    configs.push_back(a.dds_config);
  } else if (!a.run_dir.empty() && fs::exists(fs::path(a.run_dir) / ObserverConfigName(1))) {
    for (int k = 1; k <= kObserverSlots; ++k) configs.push_back(fs::path(a.run_dir) / ObserverConfigName(k));
  } else if (!getenv("CYCLONEDDS_URI")) {
    configs.push_back(ProgramDir() / "cyclonedds.xml");
  }
  for (const fs::path& c : configs) {
    if (!fs::exists(c)) return Status::NotFound(c.string() + ": no such DDS configuration");
  }
  return configs;
}

// The run controls: with the run's key (named, or its folder's), else the
// page watches only.
Status ControlsOf(const MonitorArgs& a, monitor::MonitorOptions& o) {
  o.controls = !a.read_only;
  if (!o.controls) return Status::Ok();
  const bool named = !a.control_key.empty();
  const fs::path key_path =
      named ? fs::path(a.control_key) : (a.run_dir.empty() ? fs::path() : fs::path(a.run_dir) / "control.key");
  if (!key_path.empty() && (named || fs::exists(key_path))) {
    auto key = bus::ReadControlKey(key_path.string());
    if (!key.ok()) return key.status();
    o.bus.control_key = *key;
  } else {
    o.controls = false;
    spdlog::info("no control key for the run: the dashboard watches only (--control-key FILE to control it)");
  }
  return Status::Ok();
}

// The page's intervention (monitor::MonitorOptions::intervention_of): its
// fields, each of its type, as a written intervention, resolved on the run.
StatusOr<std::string> PageIntervention(const nlohmann::json& c, const std::string& plan_bytes) {
  auto plan = ParseRunPlan(plan_bytes, "the run's plan");
  if (!plan.ok()) return plan.status();
  auto text = [&](const char* k) { return c.contains(k) && c[k].is_string() ? c[k].get<std::string>() : std::string(); };
  pb::Intervention x;
  x.set_robots(text("robots"));
  const std::string action = text("action");
  if (action == "link") {
    pb::LinkChange* l = x.mutable_link();
    if (!text("delay").empty()) l->set_delay(text("delay"));
    for (const char* k : {"loss", "duplication", "reordering", "rate_hz"}) {
      if (!c.contains(k) || c[k].is_null()) continue;
      if (!c[k].is_number()) return Status::InvalidArgument(std::string(k) + " must be a number");
      const double v = c[k].get<double>();
      if (std::string(k) == "loss") l->set_loss(v);
      if (std::string(k) == "duplication") l->set_duplication(v);
      if (std::string(k) == "reordering") l->set_reordering(v);
      if (std::string(k) == "rate_hz") l->set_rate_hz(v);
    }
    if (l->delay().empty() && !l->has_loss() && !l->has_duplication() && !l->has_reordering() && !l->has_rate_hz()) {
      return Status::InvalidArgument("link: say what changes (a delay, loss, duplication, reordering or rate)");
    }
  } else if (action == "restore-link") {
    x.set_restore_link(true);
  } else if (action == "kill") {
    x.set_kill(true);
  } else {
    return Status::InvalidArgument("unknown action \"" + action + "\" (link, restore-link or kill)");
  }
  return LiveInterventionBytes(*plan, x, action);
}

// Everything else the monitor is asked to do (after its run).
Status OptionsOf(const MonitorArgs& a, monitor::MonitorOptions& o) {
  if (a.no_web && a.record.empty()) return Status::InvalidArgument("--no-web with nothing to do: give --record FILE");
  o.describe = DescribeRunBytes;
  o.intervention_of = PageIntervention;
  o.web = !a.no_web;
  o.web_options.listen = a.listen;
  o.web_options.require_token = a.require_token;
  o.web_options.web_root = a.web_root;
  o.bus.links = a.record_links;
  o.bus.complete_events = !a.record.empty();
  if (!a.record.empty()) {
    monitor::RecorderOptions r;
    r.path = a.record;
    o.record = r;
  }
  o.frame_rate_hz = a.frame_rate_hz;
  if (Status st = ControlsOf(a, o); !st.ok()) return st;
  if (o.run) {
    o.bus.run_id = o.run->run_id;
    o.bus.robots_per_process = o.run->robots_per_process;
  }
  // Started with the run (its folder, its key): the world waits for this
  // monitor to hear every process before the clock starts.
  if (o.run && o.bus.control_key) {
    o.bus.announce_ready_hosts = (o.run->modules + o.run->robots_per_process - 1) / o.run->robots_per_process;
  }
  return Status::Ok();
}

// Joins the domain on the first configuration that takes it.
StatusOr<std::unique_ptr<monitor::Monitor>> StartOn(const std::vector<fs::path>& configs,
                                                    const monitor::MonitorOptions& o) {
  if (configs.empty()) return monitor::Monitor::Start(o);
  StatusOr<std::unique_ptr<monitor::Monitor>> m = Status::Unavailable("no DDS configuration");
  for (const fs::path& c : configs) {
    setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(c).string()).c_str(), 1);
    m = monitor::Monitor::Start(o);
    if (m.ok() || m.status().code() != Status::Code::kUnavailable) break;
  }
  return m;
}

}  // namespace

int RunMonitorCommand(const MonitorArgs& a, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla monitor: " << s.message() << "\n";
    return ExitCodeFor(s);
  };
  if (a.run_dir.empty() == !a.domain.has_value()) {
    return fail(Status::InvalidArgument("give a run folder or --domain D (one of them)"));
  }
  monitor::MonitorOptions o;
  if (Status st = RunOf(a, o); !st.ok()) return fail(st);
  auto configs = ConfigsOf(a);
  if (!configs.ok()) return fail(configs.status());
  if (Status st = OptionsOf(a, o); !st.ok()) return fail(st);

  InterruptWatcher interrupt;  // before any thread, so that they all leave the signals to it
  auto m = StartOn(*configs, o);
  if (!m.ok()) return fail(m.status());
  if (!a.no_web) out << "flotilla monitor: " << (*m)->url() << "\n" << std::flush;
  if (!a.record.empty()) out << "flotilla monitor: recording into " << a.record << "\n" << std::flush;
  const fs::path url_file = a.run_dir.empty() || a.no_web ? fs::path() : fs::path(a.run_dir) / "monitor.url";
  if (!url_file.empty()) {
    if (Status st = WriteFileAtomically(url_file.string(), (*m)->url() + "\n"); !st.ok()) spdlog::warn("{}", st.message());
  }
  (*m)->Run(interrupt.interrupted());
  const monitor::MonitorStats s = (*m)->stats();
  spdlog::info("monitor: {} scenes, {} sent to clients ({} skipped), {} bytes, {} samples rejected, {} recorded",
               s.scenes, s.web.scenes_sent, s.web.scenes_skipped, s.web.bytes_sent, s.rejected, s.recorded);
  if (!url_file.empty()) {
    std::error_code ec;
    fs::remove(url_file, ec);
  }
  if (!s.record_error.ok()) {
    err << "flotilla monitor: the recording " << a.record << " stopped: " << s.record_error.message() << "\n";
    return kExitRunFailed;
  }
  return kExitDone;
}

}  // namespace flotilla::deploy
