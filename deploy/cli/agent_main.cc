// flotilla-agent: one process of the swarm, hosting the controllers of one
// block of robots (one robot unless the plan asks for the scaling mode) on
// the DDS bus. Started by `flotilla run`; runs until the world stops the
// clock. Exit codes: 0 the world stopped the run, 1 the world vanished or
// the bus failed, 2 bad input, 3 interrupted (SIGINT/SIGTERM).
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>

#include "agent/robot_host.h"
#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/interrupt.h"
#include "deploy/cli/process_main.h"
#include "deploy/io/run_plan.h"
#include "deploy/io/schedule_io.h"
#include "deploy/launch/run_security.h"
#include "deploy/report/swarm_json.h"

namespace {

// A live intervention as the world writes it (an AppliedIntervention,
// resolved), on a swarm of `modules`.
auto LiveInterventionReader(int modules) {
  return [modules](const uint8_t* data, size_t size) -> flotilla::StatusOr<flotilla::agent::Intervention> {
    using namespace flotilla;
    pb::AppliedIntervention a;
    if (size > deploy::kMaxInterventionBytes || !a.ParseFromArray(data, static_cast<int>(size))) {
      return Status::InvalidArgument("not an AppliedIntervention");
    }
    return deploy::InterventionFromProto(a.intervention(), "live intervention " + std::to_string(a.index()), modules,
                                         {}, deploy::ScheduleForm::kResolved);
  };
}

}  // namespace

int main(int argc, char** argv) {
  using namespace flotilla;
  using namespace flotilla::deploy;
  CLI::App app{"flotilla-agent: robot controllers of a flotilla swarm on the DDS bus"};
  ProcessArgs args;
  AddProcessOptions(app, args, true);
  CLI11_PARSE(app, argc, argv);
  SetUpProcess(args, "agent-" + std::to_string(args.host));
  // Before any DDS thread exists, so that the signals reach only the watcher.
  InterruptWatcher interrupt;

  auto plan = LoadRunPlan(args.plan_path);
  if (!plan.ok()) {
    std::cerr << "flotilla-agent: " << plan.status().message() << "\n";
    return kExitBadInput;
  }
  const pb::RunPlan& p = plan->proto;
  if (args.host < 0 || args.host >= plan->hosts()) {
    std::cerr << "flotilla-agent: --host " << args.host << " is not a host of this plan (0.." << plan->hosts() - 1
              << ")\n";
    return kExitBadInput;
  }
  agent::HostConfig c;
  c.domain = p.domain_id();
  c.run_id = p.run_id();
  c.host = args.host;
  c.robots_per_host = static_cast<int>(p.robots_per_process());
  c.direct_links = p.discovery() != "hub";
  c.mailbox_group = bus::MailboxGroup(plan->hosts(), p.discovery() == "hub");
  c.modules = static_cast<int>(p.modules());
  c.rules = &plan->ruleset.ruleset;
  c.controller = plan->controller;
  c.link = plan->link;
  c.seed = p.seed();
  c.virtual_time = p.virtual_time();
  c.observers = static_cast<int>(p.observers());
  c.liveliness_lease_s = p.liveliness_lease_s() > 0 ? p.liveliness_lease_s() : 1;
  c.late_hop_s = p.late_hop_s() > 0 ? p.late_hop_s() : run_defaults::kLateHopS;
  c.interventions = plan->interventions;
  c.parse_intervention = LiveInterventionReader(static_cast<int>(p.modules()));
  c.restarted = args.restarted;
  auto security = PlannedSecurity(p, {SecureRole::kAgent, args.host});
  if (!security.ok()) {
    std::cerr << "flotilla-agent: " << security.status().message() << "\n";
    return kExitBadInput;
  }
  c.security = *security;
  auto host = agent::RobotHost::Create(c);
  if (!host.ok()) {
    spdlog::error("{}", host.status().message());
    return ExitCodeFor(host.status());
  }
  spdlog::info("robots {}..{} on domain {}", (*host)->first_robot(),
               (*host)->first_robot() + (*host)->robot_count() - 1, c.domain);
  const agent::HostEnd end = (*host)->Run(interrupt.interrupted());
  const agent::HostStats& s = (*host)->stats();
  spdlog::info("{}: {} messages sent, {} delivered, {} dropped; {} halves applied",
               end == agent::HostEnd::kStopped ? "stopped by the world"
               : end == agent::HostEnd::kWorldGone ? "the world is gone"
                                                   : "interrupted",
               s.messages_sent, s.messages_delivered, s.messages_dropped, s.halves);
  if (!p.run_dir().empty()) {
    const std::string path = (std::filesystem::path(p.run_dir()) / ("agent-" + std::to_string(args.host) + ".json")).string();
    const Status st = WriteFileAtomically(
        path, HostStatsJson(s, args.host, (*host)->first_robot(), (*host)->robot_count()).dump(2) + "\n");
    if (!st.ok()) spdlog::error("{}", st.message());
  }
  switch (end) {
    case agent::HostEnd::kStopped: return kExitDone;
    case agent::HostEnd::kWorldGone: return kExitRunFailed;
    case agent::HostEnd::kInterrupted: return kExitInterrupted;
  }
  return kExitRunFailed;
}
