#include "deploy/io/run_plan.h"

#include <cmath>

#include "agent/rng.h"
#include "deploy/io/schedule_io.h"
#include "deploy/io/textproto.h"
#include "idl/bus.h"
#include "synth/synthesis.h"

namespace flotilla::deploy {

uint32_t NewRunId() {
  uint32_t id = 0;
  while (id == 0) id = SystemRandom32();
  return id;
}

pb::RunPlan MakeRunPlan(const SimSetup& s, uint32_t run_id, uint32_t domain, const std::string& run_dir) {
  pb::RunPlan p;
  p.set_run_id(run_id);
  p.set_domain_id(domain);
  *p.mutable_ruleset() = s.ruleset_proto;
  p.set_modules(static_cast<uint32_t>(s.agent.modules));
  p.set_seed(s.ensemble.seed);
  p.set_real_time_factor(s.swarm.real_time_factor);
  p.set_robots_per_process(static_cast<uint32_t>(s.swarm.robots_per_process));
  p.set_encounter_rate_hz(s.agent.encounter_rate_hz);
  *p.mutable_link_delay() = DelayToProto(s.agent.link.delay);
  pb::Link* l = p.mutable_link();
  l->set_loss(s.agent.link.loss);
  l->set_duplication(s.agent.link.duplication);
  l->set_reordering(s.agent.link.reordering);
  l->set_rate_hz(s.agent.link.rate_hz);
  p.set_retry_s(s.agent.controller.retry_s);
  p.set_latch_timeout_s(s.agent.latch_timeout_s);
  p.set_locked(s.agent.controller.locked);
  const double pairs = 0.5 * s.agent.modules * (s.agent.modules - 1);
  p.set_unlink_rate_hz(s.agent.unlink_rate_hz.value_or(s.agent.encounter_rate_hz / pairs));
  p.set_p_rev(s.agent.controller.p_rev);
  p.mutable_stop()->set_target_yield(static_cast<uint32_t>(s.swarm.target_yield));
  p.mutable_stop()->set_time_limit_s(s.swarm.time_limit_s);
  p.set_discovery_timeout_s(s.swarm.discovery_timeout_s);
  p.set_liveliness_lease_s(s.swarm.liveliness_lease_s);
  p.set_run_dir(run_dir);
  p.set_world(s.tank ? "tank" : "well-mixed");
  p.set_discovery(s.swarm.hub ? "hub" : "all");
  p.set_pose_rate_hz(s.swarm.pose_rate_hz);
  p.set_late_hop_s(s.swarm.late_hop_s);
  p.set_security(s.swarm.security);
  p.set_virtual_time(s.swarm.virtual_time);
  p.set_restart(s.swarm.restart);
  p.set_name(s.name);
  if (s.tank) *p.mutable_tank() = s.tank_config.resolved;
  for (const agent::Intervention& x : s.agent.interventions) *p.add_intervention() = InterventionToProto(x);
  return p;
}


StatusOr<std::string> LiveInterventionBytes(const LoadedPlan& plan, const pb::Intervention& written,
                                            const std::string& where) {
  auto x = InterventionFromProto(written, where, static_cast<int>(plan.proto.modules()), plan.link,
                                 ScheduleForm::kWritten);
  if (!x.ok()) return x.status();
  return InterventionToProto(*x).SerializeAsString();
}

StatusOr<LoadedPlan> LoadRunPlan(const std::string& path) {
  auto parsed = LoadTextproto<pb::RunPlan>(path);
  if (!parsed.ok()) return parsed.status();
  return CheckRunPlan(parsed->message, parsed->map());
}

StatusOr<LoadedPlan> ParseRunPlan(const std::string& bytes, const std::string& where) {
  pb::RunPlan p;
  if (!p.ParseFromString(bytes)) return Status::InvalidArgument(where + ": not a RunPlan");
  return CheckRunPlan(p, SourceMap(where, nullptr, pb::RunPlan::descriptor()));
}

StatusOr<LoadedPlan> CheckRunPlan(const pb::RunPlan& proto, const SourceMap& map) {
  LoadedPlan plan;
  plan.proto = proto;
  const pb::RunPlan& p = plan.proto;
  auto bad = [&](const std::string& field, const std::string& what) {
    return Status::InvalidArgument(map.At(field) + ": " + what);
  };
  auto rs = RulesetFromProto(p.ruleset(), map.Nested("ruleset"));
  if (!rs.ok()) return rs.status();
  plan.ruleset = std::move(rs).value();
  if (plan.ruleset.target.abstract()) return bad("ruleset", "the swarm needs a target with connectors");
  if (plan.ruleset.ruleset.connectors() > bus::kMaxConnectors) {
    return bad("ruleset", "the swarm's robots have at most " + std::to_string(bus::kMaxConnectors) +
                              " connectors; this target has " + std::to_string(plan.ruleset.ruleset.connectors()));
  }
  if (p.modules() < 2) return bad("modules", "a swarm needs at least 2 robots");
  if (p.modules() > kMaxSwarmRobots) {
    return bad("modules", "a swarm has at most " + std::to_string(kMaxSwarmRobots) + " robots");
  }
  if (p.robots_per_process() < 1 || p.robots_per_process() > p.modules()) {
    return bad("robots_per_process", "must be from 1 to the swarm's " + std::to_string(p.modules()) + " robots");
  }
  if (!(p.real_time_factor() > 0 && p.real_time_factor() <= bus::kMaxRealTimeFactor)) {
    return bad("real_time_factor", "must be > 0 and at most " + std::to_string(static_cast<int>(bus::kMaxRealTimeFactor)));
  }
  // Rates and times: finite, and of the sign they must have (a plan on the
  // bus may come from anyone).
  struct Value {
    const char* field;
    double v;
    bool zero_ok;
  };
  for (const Value& x : {Value{"encounter_rate_hz", p.encounter_rate_hz(), false},
                         Value{"retry_s", p.retry_s(), true},
                         Value{"unlink_rate_hz", p.unlink_rate_hz(), true},
                         Value{"latch_timeout_s", p.latch_timeout_s(), true},
                         Value{"discovery_timeout_s", p.discovery_timeout_s(), true},
                         Value{"liveliness_lease_s", p.liveliness_lease_s(), true},
                         Value{"pose_rate_hz", p.pose_rate_hz(), true},
                         Value{"late_hop_s", p.late_hop_s(), true},
                         Value{"link", p.link().rate_hz(), true},
                         Value{"stop", p.stop().time_limit_s(), true}}) {
    if (!std::isfinite(x.v) || x.v < 0 || (!x.zero_ok && x.v == 0) || x.v > 1e12) {
      return bad(x.field, std::string("must be a finite number ") + (x.zero_ok ? ">= 0" : "> 0"));
    }
  }
  for (const Value& x : {Value{"p_rev", p.p_rev(), true}, Value{"link", p.link().loss(), true},
                         Value{"link", p.link().duplication(), true}, Value{"link", p.link().reordering(), true}}) {
    if (!(x.v >= 0 && x.v <= 1)) return bad(x.field, "a probability lies in 0..1");
  }
  if (p.stop().target_yield() > p.modules()) return bad("stop", "the target yield exceeds the robots");
  if (p.observers() > 16) return bad("observers", "at most 16 monitors start with a run");
  if (p.domain_id() > 232) return bad("domain_id", "a DDS domain id lies in 0..232");
  if (!p.link().delay().empty()) {
    return bad("link", "a run plan carries its delay typed, in link_delay, not as text");
  }
  auto d = DelayFromProto(p.link_delay());
  if (!d.ok()) return d.status().WithPrefix(map.At("link_delay"));
  plan.link.delay = *d;
  plan.link.loss = p.link().loss();
  plan.link.duplication = p.link().duplication();
  plan.link.reordering = p.link().reordering();
  plan.link.rate_hz = p.link().rate_hz();
  plan.controller.retry_s = p.retry_s() > 0 ? p.retry_s() : 0.5;
  plan.controller.p_rev = p.p_rev();
  plan.controller.unlink_rate_hz = p.unlink_rate_hz();
  plan.controller.locked = p.locked();
  plan.controller.contact_timeout_s = p.latch_timeout_s() > 0 ? p.latch_timeout_s() : 30;
  auto schedule = InterventionsFromProto(p.intervention(), map, static_cast<int>(p.modules()), plan.link,
                                         ScheduleForm::kResolved);
  if (!schedule.ok()) return schedule.status();
  plan.interventions = std::move(schedule).value();
  return plan;
}

}  // namespace flotilla::deploy
