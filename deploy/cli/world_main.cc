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
#include "deploy/launch/run_security.h"
#include "deploy/report/swarm_json.h"
#include "deploy/io/tank_io.h"
#include "world/tank.h"
#include "world/well_mixed.h"
#include "idl/control_auth.h"
#include "world/world_host.h"

int main(int argc, char** argv) {
  using namespace flotilla;
  using namespace flotilla::deploy;
  CLI::App app{"flotilla-world: the world of a flotilla swarm (time, encounters, latches) on the DDS bus"};
  ProcessArgs args;
  AddProcessOptions(app, args, false);
  CLI11_PARSE(app, argc, argv);
  SetUpProcess(args, "world");
  InterruptWatcher interrupt;

  auto plan = LoadRunPlan(args.plan_path);
  if (!plan.ok()) {
    std::cerr << "flotilla-world: " << plan.status().message() << "\n";
    return kExitBadInput;
  }
  const pb::RunPlan& p = plan->proto;
  const std::string world_name = args.world.empty() ? (p.world().empty() ? "well-mixed" : p.world()) : args.world;
  if (world_name != "well-mixed" && world_name != "tank") {
    std::cerr << "flotilla-world: unknown world \"" << world_name << "\" (well-mixed or tank)\n";
    return kExitBadInput;
  }
  world::WorldConfig c;
  c.domain = p.domain_id();
  c.run_id = p.run_id();
  c.modules = static_cast<int>(p.modules());
  c.robots_per_host = static_cast<int>(p.robots_per_process());
  c.rules = &plan->ruleset.ruleset;
  c.target = &plan->ruleset.target;
  c.real_time_factor = p.real_time_factor();
  c.latch_timeout_s = p.latch_timeout_s() > 0 ? p.latch_timeout_s() : 30;
  c.target_yield = static_cast<int>(p.stop().target_yield());
  c.time_limit_s = p.stop().time_limit_s();
  c.discovery_timeout_s = p.discovery_timeout_s() > 0 ? p.discovery_timeout_s() : 60;
  c.liveliness_lease_s = p.liveliness_lease_s() > 0 ? p.liveliness_lease_s() : 1;
  c.pose_rate_hz = p.pose_rate_hz() > 0 ? p.pose_rate_hz() : 10;
  c.observers = static_cast<int>(p.observers());
  c.virtual_time = p.virtual_time();
  c.restart = p.restart();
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
  if (!security.ok()) {
    std::cerr << "flotilla-world: " << security.status().message() << "\n";
    return kExitBadInput;
  }
  c.security = *security;
  const Rng env_rng(p.seed() ^ 0xE1C0'47E5'0000'0001ull, 0);
  std::unique_ptr<world::Environment> env;
  if (world_name == "tank") {
    // The plan's tank, resolved by flotilla run (or the defaults).
    auto tank = TankFromProto(p.tank(), SourceMap(args.plan_path, nullptr, nullptr), args.plan_path);
    if (!tank.ok()) {
      std::cerr << "flotilla-world: " << tank.status().message() << "\n";
      return kExitBadInput;
    }
    if (c.modules > world::MaxModules(tank->setup.model)) {
      std::cerr << "flotilla-world: " << c.modules << " modules do not fit the tank\n";
      return kExitBadInput;
    }
    env = std::make_unique<world::Tank>(tank->setup.model, tank->setup.flow, c.modules, env_rng);
  } else {
    env = std::make_unique<world::WellMixed>(p.encounter_rate_hz(), env_rng);
  }
  auto host = world::WorldHost::Create(c, std::move(env));
  if (!host.ok()) {
    spdlog::error("{}", host.status().message());
    return ExitCodeFor(host.status());
  }
  spdlog::info("{} robots in {} processes on domain {}, {}x real time", c.modules, plan->hosts(), c.domain,
               c.real_time_factor);
  const world::WorldReport r = (*host)->Run(interrupt.interrupted());
  spdlog::info("{}: yield {}/{} at {:.0f} s simulated ({:.1f} s wall)", world::WorldEndName(r.end), r.final_yield,
               r.target_yield, r.sim_s, r.wall_s);
  int code = kExitRunFailed;
  if (!p.run_dir().empty()) {
    const std::filesystem::path dir(p.run_dir());
    Status st = WriteFileAtomically((dir / "world.json").string(), WorldReportJson(r).dump(2) + "\n");
    if (st.ok()) st = WriteHistoryFile((dir / "history.pb").string(), p.ruleset(), {HistoryRun{0, r.history}});
    if (!st.ok()) {
      spdlog::error("{}", st.message());
      return kExitNotWritten;
    }
  }
  switch (r.end) {
    case world::WorldEnd::kTargetYield: code = r.target_lowered ? kExitTargetLowered : kExitDone; break;
    case world::WorldEnd::kTimeLimit: code = kExitRunFailed; break;
    case world::WorldEnd::kStopped: code = kExitInterrupted; break;
    case world::WorldEnd::kNotDiscovered: code = kExitSwarmFailed; break;
    case world::WorldEnd::kFailed: code = kExitRunFailed; break;
    case world::WorldEnd::kConflict: code = kExitSwarmFailed; break;
  }
  return code;
}
