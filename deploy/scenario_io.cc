#include "deploy/scenario_io.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "deploy/ruleset_check.h"
#include "deploy/ruleset_io.h"
#include "deploy/target_io.h"
#include "deploy/textproto.h"
#include "synth/synthesis.h"

namespace flotilla::deploy {

namespace {

std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// Above this many processes, discovery of every process by every other
// (O(N^2) on a 2-core host) takes tens of seconds: "auto" picks the hub.
constexpr int kHubAbove = 32;

std::string Resolve(const std::string& scenario_path, const std::string& file) {
  if (scenario_path.empty() || std::filesystem::path(file).is_absolute()) return file;
  return (std::filesystem::path(scenario_path).parent_path() / file).string();
}

StatusOr<NamedRuleset> Synthesized(const synth::Target& t, const std::string& algorithm, int smax,
                                   const std::string& where) {
  auto algo = synth::ParseAlgorithm(algorithm);
  if (!algo) {
    return Status::InvalidArgument(where + ": unknown algorithm \"" + algorithm +
                                   "\" (singleton, linchpin, gs or rgs)");
  }
  synth::SynthOptions o;
  o.algorithm = *algo;
  o.smax = smax;
  auto s = synth::Synthesize(t, o);
  if (!s.ok()) return s.status().WithPrefix(where);
  std::string name = algorithm;
  if (*algo == synth::Algorithm::kRgs || *algo == synth::Algorithm::kGs) name += " S_max " + std::to_string(smax);
  return NamedRuleset{name, std::move(s->ruleset)};
}

}  // namespace

StatusOr<SimSetup> LoadSimSetup(const std::string& scenario_path, const SimOverrides& ov) {
  pb::Scenario sc;
  std::optional<Parsed<pb::Scenario>> parsed;
  if (!scenario_path.empty()) {
    auto p = LoadTextproto<pb::Scenario>(scenario_path);
    if (!p.ok()) return p.status();
    parsed = std::move(p).value();
    sc = parsed->message;
  }
  const SourceMap map = parsed ? parsed->map() : SourceMap("command line", nullptr, nullptr);
  SimSetup setup;
  setup.name = sc.name();

  // The target: a flag, inline, or a file named by the scenario. A ruleset
  // file carries its own, used when no other is given.
  std::optional<StatusOr<synth::Target>> target;
  if (!ov.target_path.empty()) {
    target = LoadTarget(ov.target_path);
  } else if (sc.has_target()) {
    target = TargetFromProto(sc.target(), map.Nested("target"));
  } else if (!sc.target_file().empty()) {
    target = LoadTarget(Resolve(scenario_path, sc.target_file()));
  }
  if (target && !target->ok()) return target->status();

  // The rulesets: a file, a list to compare, or one synthesis.
  const bool algo_flags = !ov.compare.empty() || ov.algorithm.has_value();
  const std::string ruleset_path = !ov.ruleset_path.empty()              ? ov.ruleset_path
                                   : (!algo_flags && !sc.ruleset_file().empty()) ? Resolve(scenario_path, sc.ruleset_file())
                                                                          : std::string();
  if (!ruleset_path.empty()) {
    auto f = LoadRuleset(ruleset_path);
    if (!f.ok()) return f.status();
    if (!target) target = f->target;
    setup.rulesets.push_back({std::filesystem::path(ruleset_path).stem().string(), std::move(f->ruleset)});
  } else {
    if (!target) {
      return Status::InvalidArgument((scenario_path.empty() ? std::string("flotilla sim") : scenario_path) +
                                     ": no target: give --target FILE, or target_file or target in the scenario");
    }
    const synth::Target& t = **target;
    auto add = [&](const std::string& algo, int smax, const std::string& where) -> Status {
      auto r = Synthesized(t, algo, smax, where);
      if (!r.ok()) return r.status();
      setup.rulesets.push_back(std::move(r).value());
      return Status::Ok();
    };
    if (!ov.compare.empty()) {
      for (const std::string& a : ov.compare) {
        if (Status st = add(a, ov.smax.value_or(2), "--compare"); !st.ok()) return st;
      }
    } else if (!ov.algorithm && sc.compare_size() > 0) {
      for (int i = 0; i < sc.compare_size(); ++i) {
        const pb::Synthesis& c = sc.compare(i);
        const int smax = ov.smax.value_or(c.smax() ? static_cast<int>(c.smax()) : 2);
        if (Status st = add(c.algorithm().empty() ? "rgs" : c.algorithm(), smax, map.At("compare", i)); !st.ok()) {
          return st;
        }
      }
    } else {
      const pb::Synthesis& c = sc.synthesis();
      const std::string algo = ov.algorithm.value_or(c.algorithm().empty() ? "rgs" : c.algorithm());
      const int smax = ov.smax.value_or(c.smax() ? static_cast<int>(c.smax()) : 2);
      if (Status st = add(algo, smax, ov.algorithm ? std::string("--algo") : map.At("synthesis")); !st.ok()) return st;
    }
  }
  setup.target = std::move(*target).value();
  {
    synth::Synthesis syn;
    syn.ruleset = setup.rulesets.front().ruleset;
    setup.ruleset_proto = RulesetToProto(syn, setup.target, /*canonical=*/false);
    setup.ruleset_proto.set_algorithm(setup.rulesets.front().name);
  }
  if (setup.target.abstract()) {
    return Status::InvalidArgument("the microscopic model needs modules with connectors, not an abstract target");
  }
  for (const NamedRuleset& r : setup.rulesets) {
    if (r.ruleset.connectors() != setup.target.connectors()) {
      return Status::InvalidArgument("ruleset " + r.name + " is for N = " + std::to_string(r.ruleset.connectors()) +
                                     " but the target has N = " + std::to_string(setup.target.connectors()));
    }
  }
  // A ruleset from a file (perhaps edited by hand) is checked; synthesized
  // ones hold the invariants by construction (flotilla synth --check).
  if (!ruleset_path.empty()) {
    setup.warnings = RulesetWarnings(setup.rulesets.front().ruleset, setup.target, ruleset_path);
  }

  // The model and the ensemble.
  auto bad = [](const std::string& where, const std::string& what) {
    return Status::InvalidArgument(where + ": " + what);
  };
  // A positive quantity: from its flag, else from the file (0 there: not
  // given, the default), checked as strictly wherever it came from.
  auto positive = [&](std::optional<double> flag, double file, double fallback, const char* flag_name,
                      const std::string& field, const char* what) -> StatusOr<double> {
    const double v = flag.value_or(file == 0 ? fallback : file);
    if (!(v > 0) || !std::isfinite(v)) {
      return bad(flag ? std::string(flag_name) : field, std::string(what) + " must be a positive number, not " +
                                                           (std::isnan(v) ? std::string("NaN") : Num(v)));
    }
    return v;
  };
  const pb::Microscopic& m = sc.microscopic();
  setup.micro.modules = ov.modules.value_or(sc.modules() ? static_cast<int>(sc.modules()) : 24);
  if (setup.micro.modules < 2) return bad(ov.modules ? "--modules" : map.At("modules"), "a swarm needs at least 2 modules");
  if (setup.micro.modules < setup.target.size()) {
    return bad(ov.modules ? "--modules" : map.At("modules"),
               std::to_string(setup.micro.modules) + " modules cannot build the " +
                   std::to_string(setup.target.size()) + "-module target: give at least " +
                   std::to_string(setup.target.size()));
  }
  setup.ensemble.runs = ov.runs.value_or(sc.runs() ? static_cast<int>(sc.runs()) : 100);
  setup.runs_given = ov.runs.has_value() || sc.runs() != 0;
  if (setup.ensemble.runs < 1) return bad(ov.runs ? "--runs" : map.At("runs"), "at least one run");
  setup.ensemble.seed = ov.seed.value_or(sc.has_seed() ? sc.seed() : 1);
  setup.ensemble.threads = ov.threads.value_or(0);
  if (setup.ensemble.threads < 0) return bad("--threads", "must be >= 0 (0: every core)");
  setup.micro.steps = ov.steps.value_or(m.steps() ? m.steps() : 100000);
  setup.micro.sample_every = ov.sample_every.value_or(m.sample_every() ? m.sample_every() : 0);
  if (setup.micro.sample_every == 0) setup.micro.sample_every = std::max<uint64_t>(1, setup.micro.steps / 200);
  setup.micro.p_rev = ov.p_rev.value_or(m.has_p_rev() ? m.p_rev() : 0.01);
  if (!(setup.micro.p_rev >= 0 && setup.micro.p_rev <= 1)) {
    return bad(ov.p_rev ? "--p-rev" : map.At("microscopic"), "p_rev must lie in [0, 1]");
  }
  setup.micro.reverse_updates_with_p_rev = ov.reverse_p_rev || m.reverse_updates_with_p_rev();
  if (ov.mode) {
    auto mode = world::ParseMicroMode(*ov.mode);
    if (!mode) return bad("--mode", "unknown mode \"" + *ov.mode + "\" (pair, pw-edge, pw-sweep)");
    setup.micro.mode = *mode;
  } else {
    switch (m.mode()) {
      case pb::Microscopic::PW_EDGE: setup.micro.mode = world::MicroMode::kPwEdge; break;
      case pb::Microscopic::PW_SWEEP: setup.micro.mode = world::MicroMode::kPwSweep; break;
      default: setup.micro.mode = world::MicroMode::kPair; break;
    }
  }
  // The agent level.
  const std::string level = ov.level.value_or(sc.level().empty() ? "micro" : sc.level());
  if (level != "micro" && level != "agents") {
    return bad(ov.level ? "--level" : map.At("level"), "unknown level \"" + level + "\" (micro or agents)");
  }
  setup.agents = level == "agents";
  const pb::AgentLevel& al = sc.agents();
  world::AgentOptions& ag = setup.agent;
  ag.modules = setup.micro.modules;
  ag.steps = setup.micro.steps;
  ag.sample_every = setup.micro.sample_every;
  ag.controller.p_rev = setup.micro.p_rev;
  {
    auto v = positive(ov.encounter_rate_hz, al.encounter_rate_hz(), 1.0, "--encounter-rate", map.At("agents"),
                      "agents.encounter_rate_hz");
    if (!v.ok()) return v.status();
    ag.encounter_rate_hz = *v;
  }
  const std::string delay = ov.link_delay.value_or(al.link().delay().empty() ? "0" : al.link().delay());
  auto d = agent::ParseDelay(delay);
  if (!d.ok()) return d.status().WithPrefix(ov.link_delay ? "--link-delay" : map.At("agents"));
  ag.link.delay = *d;
  struct Prob {
    std::optional<double> flag;
    double file;
    double* out;
    const char* name;
  };
  for (const Prob& p : {Prob{ov.loss, al.link().loss(), &ag.link.loss, "--loss"},
                        Prob{ov.duplication, al.link().duplication(), &ag.link.duplication, "--duplication"},
                        Prob{ov.reordering, al.link().reordering(), &ag.link.reordering, "--reordering"}}) {
    *p.out = p.flag.value_or(p.file);
    if (!(*p.out >= 0 && *p.out <= 1)) return bad(p.name, "a probability must lie in [0, 1]");
  }
  ag.link.rate_hz = ov.link_rate_hz.value_or(al.link().rate_hz());
  if (ag.link.rate_hz < 0) return bad("--link-rate", "must be >= 0 (0: no limit)");
  {
    auto v = positive(ov.retry_s, al.retry_s(), 0.5, "--retry", map.At("agents"), "agents.retry_s");
    if (!v.ok()) return v.status();
    ag.controller.retry_s = *v;
    v = positive(ov.latch_timeout_s, al.latch_timeout_s(), 30.0, "--latch-timeout", map.At("agents"),
                 "agents.latch_timeout_s");
    if (!v.ok()) return v.status();
    ag.latch_timeout_s = *v;
  }
  if (ov.unlink_rate_hz) {
    ag.unlink_rate_hz = *ov.unlink_rate_hz;
  } else if (al.has_unlink_rate_hz()) {
    ag.unlink_rate_hz = al.unlink_rate_hz();
  }
  if (ag.unlink_rate_hz && !(*ag.unlink_rate_hz >= 0 && std::isfinite(*ag.unlink_rate_hz))) {
    return bad(ov.unlink_rate_hz ? "--unlink-rate" : map.At("agents"), "the unlink rate must be >= 0");
  }
  // The world the agents meet in.
  const std::string world_name = ov.world.value_or(sc.world().empty() ? "well-mixed" : sc.world());
  if (world_name != "well-mixed" && world_name != "tank") {
    return bad(ov.world ? "--world" : map.At("world"), "unknown world \"" + world_name + "\" (well-mixed or tank)");
  }
  if (world_name == "tank") {
    if (ov.level == "micro" || (!ov.level && sc.level() == "micro")) {
      return bad(ov.level ? "--level" : map.At("level"),
                 "the tank moves robot controllers: it needs the agent level, not \"micro\"");
    }
    if (setup.target.connectors() != 4) {
      return bad(ov.world ? "--world" : map.At("world"),
                 "the tank's Lily modules are square (N = 4): a target of modules with N = " +
                     std::to_string(setup.target.connectors()) + " cannot be built there (use the well-mixed world)");
    }
    setup.agents = true;
    setup.tank = true;
    pb::Tank tp = sc.tank();
    if (!ov.flow_path.empty()) tp.set_flow_file(std::filesystem::absolute(ov.flow_path).string());
    auto tc = TankFromProto(tp, map.Nested("tank"), scenario_path);
    if (!tc.ok()) return tc.status();
    setup.tank_config = std::move(tc).value();
    if (ov.duration_s) {
      if (!(*ov.duration_s > 0)) return bad("--duration", "must be > 0");
      setup.tank_config.duration_s = *ov.duration_s;
      setup.tank_config.resolved.set_duration_s(*ov.duration_s);
    }
    const TankConfig& t = setup.tank_config;
    if (ag.modules > world::MaxModules(t.setup.model)) {
      return bad(ov.modules ? "--modules" : map.At("modules"),
                 std::to_string(ag.modules) + " modules do not fit a tank of radius " +
                     std::to_string(t.setup.model.tank_radius_m) + " m (at most " +
                     std::to_string(world::MaxModules(t.setup.model)) + "; make tank.radius_m larger)");
    }
    ag.world = world::WorldKind::kTank;
    ag.tank = t.setup;
    const double dt = t.setup.model.step_s;
    ag.steps = static_cast<uint64_t>(std::llround(t.duration_s / dt));
    ag.sample_every = std::max<uint64_t>(1, static_cast<uint64_t>(std::llround(t.sample_every_s / dt)));
    setup.micro.steps = ag.steps;
    setup.micro.sample_every = ag.sample_every;
  } else if (ov.duration_s || !ov.flow_path.empty()) {
    return bad(ov.duration_s ? "--duration" : "--flow", "only the tank world (--world tank) has a duration and a flow");
  }
  // The process swarm and the stop condition.
  const pb::Swarm& sw = sc.swarm();
  SwarmOptions& so = setup.swarm;
  {
    auto v = positive(ov.real_time_factor, sw.real_time_factor(), 50.0, "--rtf", map.At("swarm"),
                      "swarm.real_time_factor");
    if (!v.ok()) return v.status();
    so.real_time_factor = *v;
    v = positive(std::nullopt, sw.discovery_timeout_s(), 60.0, "", map.At("swarm"), "swarm.discovery_timeout_s");
    if (!v.ok()) return v.status();
    so.discovery_timeout_s = *v;
    if (sw.liveliness_lease_s() != 0) {
      v = positive(std::nullopt, sw.liveliness_lease_s(), 1.0, "", map.At("swarm"), "swarm.liveliness_lease_s");
      if (!v.ok()) return v.status();
    }
  }
  so.robots_per_process = ov.robots_per_process.value_or(sw.robots_per_process() ? static_cast<int>(sw.robots_per_process()) : 1);
  if (so.robots_per_process < 1) return bad("--robots-per-process", "must be >= 1");
  // Past a few dozen processes discovery starves the processes that assert
  // liveliness; a short lease then declares live robots dead.
  const int processes = (setup.micro.modules + so.robots_per_process - 1) / so.robots_per_process;
  so.liveliness_lease_s = sw.liveliness_lease_s() > 0 ? sw.liveliness_lease_s() : (processes > 32 ? 10.0 : 1.0);
  const std::string discovery = ov.discovery.value_or(sw.discovery().empty() ? "auto" : sw.discovery());
  if (discovery != "auto" && discovery != "all" && discovery != "hub") {
    return bad(ov.discovery ? "--discovery" : map.At("swarm"), "unknown discovery \"" + discovery + "\" (auto, all or hub)");
  }
  so.hub = discovery == "hub" || (discovery == "auto" && processes > kHubAbove);
  so.domain_id = ov.domain_id.value_or(sw.domain_id());
  if (so.domain_id > 232) return bad(ov.domain_id ? "--domain" : map.At("swarm"), "a DDS domain id lies in 0..232");
  so.target_yield = ov.target_yield.value_or(static_cast<int>(sc.stop().target_yield()));
  const int most = setup.micro.modules / setup.target.size();
  if (so.target_yield < 0 || so.target_yield > most) {
    return bad(ov.target_yield ? "--target-yield" : map.At("stop"),
               "target yield " + std::to_string(so.target_yield) + " is more than " +
                   std::to_string(setup.micro.modules) + " modules allow (" + std::to_string(most) + ")");
  }
  so.pose_rate_hz = ov.pose_rate_hz.value_or(sw.pose_rate_hz() != 0 ? sw.pose_rate_hz() : 10.0);
  if (!(so.pose_rate_hz > 0 && so.pose_rate_hz <= 100)) {
    return bad(ov.pose_rate_hz ? "--pose-rate" : map.At("swarm"), "the pose rate lies in (0, 100] per second");
  }
  so.security = ov.secure.value_or(sw.security());
  if (!sw.time().empty() && sw.time() != "real" && sw.time() != "virtual") {
    return bad(map.At("swarm"), "unknown swarm.time \"" + sw.time() + "\" (real or virtual)");
  }
  so.virtual_time = ov.virtual_time.value_or(sw.time() == "virtual");
  so.time_limit_s = ov.time_limit_s.value_or(sc.stop().time_limit_s());
  if (so.time_limit_s < 0) return bad(ov.time_limit_s ? "--time-limit" : map.At("stop"), "must be >= 0 (0: none)");
  setup.scenario_path = scenario_path;
  return setup;
}

}  // namespace flotilla::deploy
