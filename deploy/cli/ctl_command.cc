#include "deploy/cli/ctl_command.h"

#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <thread>

#include "deploy/cli/cli_checks.h"
#include "deploy/io/exit_code.h"
#include "deploy/io/run_plan.h"
#include "deploy/io/schedule_io.h"
#include "deploy/launch/dds_config.h"
#include "deploy/launch/program_dir.h"
#include "deploy/launch/run_control_client.h"
#include "deploy/launch/run_security.h"
#include "idl/control_auth.h"
#include "idl/host_clock.h"

namespace flotilla::deploy {

namespace fs = std::filesystem;

CLI::App* AddCtlCommand(CLI::App& app, CtlArgs& a) {
  CLI::App* cmd = app.add_subcommand(
      "ctl", "Act on a running swarm: an intervention now (link, restore-link, kill) or pause, resume, stop, rtf");
  cmd->add_option("run_folder", a.run_dir, "The run's folder (flotilla run --out): its plan and control key")
      ->required();
  cmd->add_option("action", a.action,
                  "link (the robots' hops take a new link), restore-link (the scenario's again), kill (their "
                  "processes), pause, resume, stop, rtf (a new real-time factor)")
      ->required()
      ->check(CLI::IsMember({"link", "restore-link", "kill", "pause", "resume", "stop", "rtf"}));
  cmd->add_option("--robots", a.robots, "The robots an intervention acts on: ids and ranges, \"0-11,14\" (default: every robot)");
  cmd->add_option("--delay", a.delay, "link: the per-hop delay (const:S, uniform:LO,HI, normal:M,SD, exp:M, samples:FILE)");
  cmd->add_option("--loss", a.loss, "link: probability a message is lost")->check(Within(0, 1));
  cmd->add_option("--duplication", a.duplication, "link: probability a message arrives twice")->check(Within(0, 1));
  cmd->add_option("--reordering", a.reordering, "link: probability a message is overtaken")->check(Within(0, 1));
  cmd->add_option("--rate", a.rate_hz, "link: messages per second per connector (0: no limit)")->check(AtLeast(0));
  cmd->add_option("--factor", a.factor, "rtf: the new real-time factor")->check(Above(0));
  cmd->add_option("--wait", a.wait_s, "Wall seconds to wait for the world's answer")->check(Above(0))->capture_default_str();
  cmd->add_option("--dds-config", a.dds_config, "Cyclone DDS configuration (default: the run folder's, or cyclonedds.xml beside flotilla)");
  return cmd;
}

namespace {

// The intervention the flags ask for, resolved on the run's swarm and link
// as a schedule's is; its bytes as the world reads them.
StatusOr<std::string> InterventionOf(const CtlArgs& a, const LoadedPlan& plan) {
  pb::Intervention x;
  x.set_robots(a.robots);
  if (a.action == "link") {
    pb::LinkChange* c = x.mutable_link();
    if (a.delay) c->set_delay(*a.delay);
    if (a.loss) c->set_loss(*a.loss);
    if (a.duplication) c->set_duplication(*a.duplication);
    if (a.reordering) c->set_reordering(*a.reordering);
    if (a.rate_hz) c->set_rate_hz(*a.rate_hz);
    if (!a.delay && !a.loss && !a.duplication && !a.reordering && !a.rate_hz) {
      return Status::InvalidArgument("link: say what changes (--delay, --loss, --duplication, --reordering, --rate)");
    }
  } else if (a.action == "restore-link") {
    x.set_restore_link(true);
  } else {
    x.set_kill(true);
  }
  return LiveInterventionBytes(plan, x, "flotilla ctl " + a.action);
}

// The DDS configurations to try in turn (as flotilla monitor's): under hub
// discovery one for each observer slot of the run folder.
std::vector<fs::path> ConfigsOf(const CtlArgs& a) {
  if (!a.dds_config.empty()) return {a.dds_config};
  if (fs::exists(fs::path(a.run_dir) / ObserverConfigName(1))) {
    std::vector<fs::path> v;
    for (int k = 1; k <= kObserverSlots; ++k) v.push_back(fs::path(a.run_dir) / ObserverConfigName(k));
    return v;
  }
  if (getenv("CYCLONEDDS_URI")) return {};
  return {ProgramDir() / "cyclonedds.xml"};
}

StatusOr<RunControlClient> Connect(const CtlArgs& a, const LoadedPlan& plan, const bus::ControlKey& key) {
  auto security = PlannedSecurity(plan.proto, {SecureRole::kMonitor, 0});
  if (!security.ok()) return security.status();
  const std::vector<fs::path> configs = ConfigsOf(a);
  if (configs.empty()) return RunControlClient::Open(plan.proto.domain_id(), plan.proto.run_id(), key, *security);
  StatusOr<RunControlClient> c = Status::Unavailable("no DDS configuration");
  for (const fs::path& f : configs) {
    if (!fs::exists(f)) return Status::NotFound(f.string() + ": no such DDS configuration");
    setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(f).string()).c_str(), 1);
    c = RunControlClient::Open(plan.proto.domain_id(), plan.proto.run_id(), key, *security);
    if (c.ok()) break;
  }
  return c;
}

std::string Secs(int64_t ns) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3) << static_cast<double>(ns) * 1e-9 << " s";
  return o.str();
}

// Until the world says it carried out `sent` (an intervention as this
// client wrote it, one it had not heard before).
int AwaitIntervention(RunControlClient& c, const std::string& sent, const CtlArgs& a, std::ostream& out,
                      std::ostream& err) {
  const int64_t deadline = bus::MonotonicNs() + static_cast<int64_t>(a.wait_s * 1e9);
  while (bus::MonotonicNs() < deadline) {
    for (const RunControlClient::Heard& h : c.TakeInterventions()) {
      pb::AppliedIntervention x;
      if (!x.ParseFromString(h.bytes) || x.intervention().SerializeAsString() != sent) continue;
      out << "flotilla ctl: intervention " << h.index << " at " << Secs(h.sim_time_ns)
          << " simulated: " << x.description() << "\n";
      return kExitDone;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  err << "flotilla ctl: the world did not say it carried the intervention out within " << a.wait_s
      << " s (refused: see its world.log)\n";
  return kExitRunFailed;
}

// Until the world's status shows the command done.
int AwaitState(RunControlClient& c, const CtlArgs& a, std::ostream& out, std::ostream& err) {
  const uint8_t want = a.action == "pause" ? bus::kPaused : a.action == "stop" ? bus::kStopped : bus::kRunning;
  const int64_t deadline = bus::MonotonicNs() + static_cast<int64_t>(a.wait_s * 1e9);
  while (bus::MonotonicNs() < deadline) {
    if (auto s = c.Poll(); s && s->state == want && (a.action != "rtf" || s->real_time_factor == a.factor)) {
      out << "flotilla ctl: " << (a.action == "rtf" ? "real-time factor " + std::to_string(a.factor) : a.action)
          << (a.action == "stop" ? "ped" : a.action == "rtf" ? "" : "d") << " at " << Secs(s->sim_time_ns)
          << " simulated\n";
      return kExitDone;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  err << "flotilla ctl: the world's status did not show " << a.action << " within " << a.wait_s << " s\n";
  return kExitRunFailed;
}

}  // namespace

int RunCtl(const CtlArgs& a, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla ctl: " << s.message() << "\n";
    return ExitCodeFor(s);
  };
  const fs::path plan_path = fs::path(a.run_dir) / "plan.textproto";
  if (!fs::exists(plan_path)) return fail(Status::InvalidArgument(a.run_dir + ": not a run folder (no plan.textproto)"));
  auto plan = LoadRunPlan(plan_path.string());
  if (!plan.ok()) return fail(plan.status());
  const bool intervention = a.action == "link" || a.action == "restore-link" || a.action == "kill";
  if (a.action == "rtf" && !(a.factor > 0)) return fail(Status::InvalidArgument("rtf: give --factor X"));
  std::string bytes;
  if (intervention) {
    auto b = InterventionOf(a, *plan);
    if (!b.ok()) return fail(b.status());
    bytes = std::move(b).value();
  }
  auto key = bus::ReadControlKey((fs::path(a.run_dir) / "control.key").string());
  if (!key.ok()) return fail(key.status());
  auto client = Connect(a, *plan, *key);
  if (!client.ok()) return fail(client.status());
  if (Status st = client->WaitForWorld(a.wait_s); !st.ok()) return fail(st);
  client->TakeInterventions();  // the run's before this one
  const uint8_t command = intervention           ? bus::kIntervene
                          : a.action == "pause"  ? bus::kPause
                          : a.action == "resume" ? bus::kResume
                          : a.action == "stop"   ? bus::kStop
                                                 : bus::kSetFactor;
  if (Status st = client->Send(command, a.factor, bytes); !st.ok()) return fail(st);
  return intervention ? AwaitIntervention(*client, bytes, a, out, err) : AwaitState(*client, a, out, err);
}

}  // namespace flotilla::deploy
