// flotilla-world: the world of a process swarm. Owns simulated time, the
// environment (well-mixed encounters, or the Bullet tank, whose poses it
// publishes) and the latch table; waits for every robot, runs to
// the plan's stop condition, and writes world.json and history.pb into the
// run folder. Exit codes: 0 target yield reached, 1 time limit reached
// without it or the world failed, 2 bad input, 3 stopped (request, SIGINT or
// SIGTERM), 4 robots not discovered in time.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>

#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/io/history_io.h"
#include "deploy/launch/interrupt.h"
#include "deploy/cli/process_main.h"
#include "deploy/io/run_plan.h"
#include "deploy/io/schedule_io.h"
#include "deploy/launch/run_security.h"
#include "deploy/report/swarm_json.h"
#include "deploy/io/tank_io.h"
#include "world/tank.h"
#include "world/well_mixed.h"
#include "idl/control_auth.h"
#include "world/world_host.h"

namespace {

using namespace flotilla;
using namespace flotilla::deploy;

// The world's configuration from the run's plan (a field the plan leaves
// out takes WorldConfig's own default).
StatusOr<world::WorldConfig> ConfigOf(const LoadedPlan& plan) {
  const pb::RunPlan& p = plan.proto;
  const world::WorldConfig defaults;
  world::WorldConfig c;
  c.domain = p.domain_id();
  c.run_id = p.run_id();
  c.modules = static_cast<int>(p.modules());
  c.robots_per_host = static_cast<int>(p.robots_per_process());
  c.mailbox_group = bus::MailboxGroup(plan.hosts(), p.discovery() == "hub");
  c.rules = &plan.ruleset.ruleset;
  c.target = &plan.ruleset.target;
  c.real_time_factor = p.real_time_factor();
  c.latch_timeout_s = p.latch_timeout_s() > 0 ? p.latch_timeout_s() : defaults.latch_timeout_s;
  c.target_yield = static_cast<int>(p.stop().target_yield());
  c.time_limit_s = p.stop().time_limit_s();
  c.discovery_timeout_s = p.discovery_timeout_s() > 0 ? p.discovery_timeout_s() : defaults.discovery_timeout_s;
  c.liveliness_lease_s = p.liveliness_lease_s() > 0 ? p.liveliness_lease_s() : defaults.liveliness_lease_s;
  c.pose_rate_hz = p.pose_rate_hz() > 0 ? p.pose_rate_hz() : defaults.pose_rate_hz;
  c.observers = static_cast<int>(p.observers());
  c.virtual_time = p.virtual_time();
  c.restart = p.restart();
  c.interventions = plan.interventions;
  for (size_t i = 0; i < plan.interventions.size(); ++i) {
    pb::AppliedIntervention a;  // its time is the sample's
    a.set_index(static_cast<uint32_t>(i));
    *a.mutable_intervention() = InterventionToProto(plan.interventions[i]);
    a.set_description(plan.interventions[i].Describe());
    c.intervention_wire.push_back(a.SerializeAsString());
  }
  // A live intervention (a run control's): resolved as a plan's are, on
  // this run's swarm and link.
  const int modules = static_cast<int>(p.modules());
  const agent::LinkOptions base = plan.link;
  c.parse_intervention = [modules, base](const uint8_t* data, size_t size,
                                         int index) -> StatusOr<world::LiveIntervention> {
    pb::Intervention x;
    if (size > kMaxInterventionBytes || !x.ParseFromArray(data, static_cast<int>(size))) {
      return Status::InvalidArgument("not an Intervention");
    }
    auto what = InterventionFromProto(x, "live intervention " + std::to_string(index), modules, base,
                                      ScheduleForm::kResolved);
    if (!what.ok()) return what.status();
    pb::AppliedIntervention a;
    a.set_index(static_cast<uint32_t>(index));
    *a.mutable_intervention() = InterventionToProto(*what);
    a.set_description(what->Describe());
    return world::LiveIntervention{std::move(what).value(), a.SerializeAsString()};
  };
  // Observers that join without the run folder learn the run from this.
  p.SerializeToString(&c.run_info);
  // Run controls are signed with the key the launcher left in the run folder.
  if (!p.run_dir().empty()) {
    auto key = bus::ReadControlKey((std::filesystem::path(p.run_dir()) / "control.key").string());
    if (key.ok()) {
      c.control_key = *key;
    } else {
      spdlog::warn("{}: run controls (stop, pause, a new factor) will be refused", key.status().message());
    }
  }
  auto security = PlannedSecurity(p, {SecureRole::kWorld, 0});
  if (!security.ok()) return security.status();
  c.security = *security;
  return c;
}

// Where the robots meet: well mixed, or the plan's tank (resolved by
// flotilla run, or the defaults).
StatusOr<std::unique_ptr<world::Environment>> EnvironmentOf(const pb::RunPlan& p, const std::string& world_name,
                                                            const std::string& plan_path, int modules) {
  const Rng env_rng(p.seed() ^ 0xE1C0'47E5'0000'0001ull, 0);
  if (world_name != "tank") return std::unique_ptr<world::Environment>(std::make_unique<world::WellMixed>(p.encounter_rate_hz(), env_rng));
  auto tank = TankFromProto(p.tank(), SourceMap(plan_path, nullptr, nullptr), plan_path);
  if (!tank.ok()) return tank.status();
  if (modules > world::MaxModules(tank->setup.model)) {
    return Status::InvalidArgument(std::to_string(modules) + " modules do not fit the tank");
  }
  return std::unique_ptr<world::Environment>(
      std::make_unique<world::Tank>(tank->setup.model, tank->setup.flow, modules, env_rng));
}

// world.json and history.pb, each whole or not at all.
Status WriteResults(const pb::RunPlan& p, const world::WorldReport& r) {
  if (p.run_dir().empty()) return Status::Ok();
  const std::filesystem::path dir(p.run_dir());
  Status st = WriteFileAtomically((dir / "world.json").string(), WorldReportJson(r).dump(2) + "\n");
  if (st.ok()) st = WriteHistoryFile((dir / "history.pb").string(), p.ruleset(), {HistoryRun{0, r.history}});
  return st;
}

int ExitFor(const world::WorldReport& r) {
  switch (r.end) {
    case world::WorldEnd::kTargetYield: return r.target_lowered ? kExitTargetLowered : kExitDone;
    case world::WorldEnd::kTimeLimit: return kExitRunFailed;
    case world::WorldEnd::kStopped: return kExitInterrupted;
    case world::WorldEnd::kNotDiscovered: return kExitSwarmFailed;
    case world::WorldEnd::kFailed: return kExitRunFailed;
    case world::WorldEnd::kConflict: return kExitSwarmFailed;
  }
  return kExitRunFailed;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flotilla-world: the world of a flotilla swarm (time, encounters, latches) on the DDS bus"};
  ProcessArgs args;
  AddProcessOptions(app, args, false);
  CLI11_PARSE(app, argc, argv);
  SetUpProcess(args, "world");
  InterruptWatcher interrupt;
  auto bad = [](const Status& s) {
    std::cerr << "flotilla-world: " << s.message() << "\n";
    return kExitBadInput;
  };

  auto plan = LoadRunPlan(args.plan_path);
  if (!plan.ok()) return bad(plan.status());
  const pb::RunPlan& p = plan->proto;
  const std::string world_name = args.world.empty() ? (p.world().empty() ? "well-mixed" : p.world()) : args.world;
  if (world_name != "well-mixed" && world_name != "tank") {
    return bad(Status::InvalidArgument("unknown world \"" + world_name + "\" (well-mixed or tank)"));
  }
  auto c = ConfigOf(*plan);
  if (!c.ok()) return bad(c.status());
  auto env = EnvironmentOf(p, world_name, args.plan_path, c->modules);
  if (!env.ok()) return bad(env.status());
  auto host = world::WorldHost::Create(*c, std::move(env).value());
  if (!host.ok()) {
    spdlog::error("{}", host.status().message());
    return ExitCodeFor(host.status());
  }
  spdlog::info("{} robots in {} processes on domain {}, {}x real time", c->modules, plan->hosts(), c->domain,
               c->real_time_factor);
  const world::WorldReport r = (*host)->Run(interrupt.interrupted());
  spdlog::info("{}: yield {}/{} at {:.0f} s simulated ({:.1f} s wall)", world::WorldEndName(r.end), r.final_yield,
               r.target_yield, r.sim_s, r.wall_s);
  if (Status st = WriteResults(p, r); !st.ok()) {
    spdlog::error("{}", st.message());
    return kExitNotWritten;
  }
  return ExitFor(r);
}
