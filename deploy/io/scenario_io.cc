#include "deploy/io/scenario_io.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "deploy/io/ruleset_check.h"
#include "deploy/io/ruleset_io.h"
#include "deploy/io/schedule_io.h"
#include "deploy/io/target_io.h"
#include "deploy/io/textproto.h"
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

namespace {

// Builds a SimSetup in stages, each reading its part of the scenario (and
// the flags that override it) and checking it.
class SetupLoader {
 public:
  SetupLoader(const std::string& path, const SimOverrides& ov, const pb::Scenario& sc, const SourceMap& map)
      : path_(path), ov_(ov), sc_(sc), map_(map) {}

  // The target (a flag, inline, or a file named by the scenario; a ruleset
  // file carries its own, used when no other is given) and the rulesets.
  Status Rulesets(SimSetup& setup) const {
    std::optional<StatusOr<synth::Target>> target = ChosenTarget();
    if (target && !target->ok()) return target->status();

    // The rulesets: a file, a list to compare, or one synthesis.
    const bool algo_flags = !ov_.compare.empty() || ov_.algorithm.has_value();
    const std::string ruleset_path = !ov_.ruleset_path.empty()                      ? ov_.ruleset_path
                                     : (!algo_flags && !sc_.ruleset_file().empty()) ? Resolve(path_, sc_.ruleset_file())
                                                                                    : std::string();
    if (ov_.ruleset) {
      if (!target) return Status::InvalidArgument("a ruleset without its target");
      setup.rulesets.push_back(*ov_.ruleset);
    } else if (!ruleset_path.empty()) {
      auto f = LoadRuleset(ruleset_path);
      if (!f.ok()) return f.status();
      if (!target) target = f->target;
      setup.rulesets.push_back({std::filesystem::path(ruleset_path).stem().string(), std::move(f->ruleset)});
    } else {
      if (!target) {
        return Status::InvalidArgument((path_.empty() ? std::string("flotilla sim") : path_) +
                                       ": no target: give --target FILE, or target_file or target in the scenario");
      }
      if (Status st = Synthesize(**target, setup); !st.ok()) return st;
    }
    setup.target = std::move(*target).value();
    synth::Synthesis syn;
    syn.ruleset = setup.rulesets.front().ruleset;
    setup.ruleset_proto = RulesetToProto(syn, setup.target, /*canonical=*/false);
    setup.ruleset_proto.set_algorithm(setup.rulesets.front().name);
    if (Status st = CheckRulesets(setup); !st.ok()) return st;
    // A ruleset from a file (perhaps edited by hand) is checked; synthesized
    // ones hold the invariants by construction (flotilla synth --check).
    if (!ov_.ruleset && !ruleset_path.empty()) {
      setup.warnings = RulesetWarnings(setup.rulesets.front().ruleset, setup.target, ruleset_path);
    }
    return Status::Ok();
  }

  // The target a flag or the scenario names, if any.
  std::optional<StatusOr<synth::Target>> ChosenTarget() const {
    if (ov_.target) return StatusOr<synth::Target>(*ov_.target);
    if (!ov_.target_path.empty()) return LoadTarget(ov_.target_path);
    if (sc_.has_target()) return TargetFromProto(sc_.target(), map_.Nested("target"));
    if (!sc_.target_file().empty()) return LoadTarget(Resolve(path_, sc_.target_file()));
    return std::nullopt;
  }

  // The rulesets synthesized for the target: --compare's, the scenario's
  // compare list, or its one synthesis (--algo and --smax over it).
  Status Synthesize(const synth::Target& t, SimSetup& setup) const {
    auto add = [&](const std::string& algo, int smax, const std::string& where) -> Status {
      auto r = Synthesized(t, algo, smax, where);
      if (!r.ok()) return r.status();
      setup.rulesets.push_back(std::move(r).value());
      return Status::Ok();
    };
    const int default_smax = synth::SynthOptions{}.smax;
    if (!ov_.compare.empty()) {
      for (const std::string& a : ov_.compare) {
        if (Status st = add(a, ov_.smax.value_or(default_smax), "--compare"); !st.ok()) return st;
      }
      return Status::Ok();
    }
    if (!ov_.algorithm && sc_.compare_size() > 0) {
      for (int i = 0; i < sc_.compare_size(); ++i) {
        const pb::Synthesis& c = sc_.compare(i);
        const int smax = ov_.smax.value_or(c.smax() ? static_cast<int>(c.smax()) : default_smax);
        if (Status st = add(c.algorithm().empty() ? "rgs" : c.algorithm(), smax, map_.At("compare", i)); !st.ok()) {
          return st;
        }
      }
      return Status::Ok();
    }
    const pb::Synthesis& c = sc_.synthesis();
    const std::string algo = ov_.algorithm.value_or(c.algorithm().empty() ? "rgs" : c.algorithm());
    const int smax = ov_.smax.value_or(c.smax() ? static_cast<int>(c.smax()) : default_smax);
    return add(algo, smax, ov_.algorithm ? std::string("--algo") : map_.At("synthesis"));
  }

  // The microscopic model needs connectors, and every ruleset the target's.
  static Status CheckRulesets(const SimSetup& setup) {
    if (setup.target.abstract()) {
      return Status::InvalidArgument("the microscopic model needs modules with connectors, not an abstract target");
    }
    for (const NamedRuleset& r : setup.rulesets) {
      if (r.ruleset.connectors() != setup.target.connectors()) {
        return Status::InvalidArgument("ruleset " + r.name + " is for N = " + std::to_string(r.ruleset.connectors()) +
                                       " but the target has N = " + std::to_string(setup.target.connectors()));
      }
    }
    return Status::Ok();
  }

  // The microscopic model and the ensemble.
  Status Ensemble(SimSetup& setup) const {
    const pb::Microscopic& m = sc_.microscopic();
    setup.micro.modules = ov_.modules.value_or(sc_.modules() ? static_cast<int>(sc_.modules()) : world::MicroOptions{}.modules);
    if (setup.micro.modules < 2)
      return Bad(ov_.modules ? "--modules" : map_.At("modules"), "a swarm needs at least 2 modules");
    if (setup.micro.modules < setup.target.size()) {
      return Bad(ov_.modules ? "--modules" : map_.At("modules"),
                 std::to_string(setup.micro.modules) + " modules cannot build the " +
                     std::to_string(setup.target.size()) + "-module target: give at least " +
                     std::to_string(setup.target.size()));
    }
    setup.ensemble.runs = ov_.runs.value_or(sc_.runs() ? static_cast<int>(sc_.runs()) : 100);
    setup.runs_given = ov_.runs.has_value() || sc_.runs() != 0;
    if (setup.ensemble.runs < 1) return Bad(ov_.runs ? "--runs" : map_.At("runs"), "at least one run");
    setup.ensemble.seed = ov_.seed.value_or(sc_.has_seed() ? sc_.seed() : 1);
    setup.ensemble.threads = ov_.threads.value_or(0);
    if (setup.ensemble.threads < 0) return Bad("--threads", "must be >= 0 (0: every core)");
    setup.micro.steps = ov_.steps.value_or(m.steps() ? m.steps() : 100000);
    setup.micro.sample_every = ov_.sample_every.value_or(m.sample_every() ? m.sample_every() : 0);
    if (setup.micro.sample_every == 0) setup.micro.sample_every = std::max<uint64_t>(1, setup.micro.steps / 200);
    setup.micro.p_rev = ov_.p_rev.value_or(m.has_p_rev() ? m.p_rev() : 0.01);
    if (!(setup.micro.p_rev >= 0 && setup.micro.p_rev <= 1)) {
      return Bad(ov_.p_rev ? "--p-rev" : map_.At("microscopic"), "p_rev must lie in [0, 1]");
    }
    setup.micro.reverse_updates_with_p_rev = ov_.reverse_p_rev || m.reverse_updates_with_p_rev();
    if (ov_.mode) {
      auto mode = world::ParseMicroMode(*ov_.mode);
      if (!mode) return Bad("--mode", "unknown mode \"" + *ov_.mode + "\" (pair, pw-edge, pw-sweep)");
      setup.micro.mode = *mode;
    } else {
      switch (m.mode()) {
        case pb::Microscopic::PW_EDGE:
          setup.micro.mode = world::MicroMode::kPwEdge;
          break;
        case pb::Microscopic::PW_SWEEP:
          setup.micro.mode = world::MicroMode::kPwSweep;
          break;
        default:
          setup.micro.mode = world::MicroMode::kPair;
          break;
      }
    }
    if (ov_.sampler) {
      auto sampler = world::ParseMicroSampler(*ov_.sampler);
      if (!sampler) return Bad("--sampler", "unknown sampler \"" + *ov_.sampler + "\" (steps, events)");
      setup.micro.sampler = *sampler;
    } else {
      setup.micro.sampler = m.sampler() == pb::Microscopic::EVENTS ? world::MicroSampler::kEvents
                                                                   : world::MicroSampler::kSteps;
    }
    return Status::Ok();
  }

  // The agent level: robot controllers and their link.
  Status Agents(SimSetup& setup) const {
    const std::string level = ov_.level.value_or(sc_.level().empty() ? "micro" : sc_.level());
    if (level != "micro" && level != "agents") {
      return Bad(ov_.level ? "--level" : map_.At("level"), "unknown level \"" + level + "\" (micro or agents)");
    }
    setup.agents = level == "agents";
    const pb::AgentLevel& al = sc_.agents();
    world::AgentOptions& ag = setup.agent;
    ag.modules = setup.micro.modules;
    ag.steps = setup.micro.steps;
    ag.sample_every = setup.micro.sample_every;
    ag.controller.p_rev = setup.micro.p_rev;
    {
      auto v = Positive(ov_.encounter_rate_hz, al.encounter_rate_hz(), world::AgentOptions{}.encounter_rate_hz, "--encounter-rate", map_.At("agents"),
                        "agents.encounter_rate_hz");
      if (!v.ok()) return v.status();
      ag.encounter_rate_hz = *v;
    }
    const std::string delay = ov_.link_delay.value_or(al.link().delay().empty() ? "0" : al.link().delay());
    auto d = agent::ParseDelay(delay);
    if (!d.ok()) return d.status().WithPrefix(ov_.link_delay ? "--link-delay" : map_.At("agents"));
    ag.link.delay = *d;
    struct Prob {
      std::optional<double> flag;
      double file;
      double* out;
      const char* name;
    };
    for (const Prob& p : {Prob{ov_.loss, al.link().loss(), &ag.link.loss, "--loss"},
                          Prob{ov_.duplication, al.link().duplication(), &ag.link.duplication, "--duplication"},
                          Prob{ov_.reordering, al.link().reordering(), &ag.link.reordering, "--reordering"}}) {
      *p.out = p.flag.value_or(p.file);
      if (!(*p.out >= 0 && *p.out <= 1)) return Bad(p.name, "a probability must lie in [0, 1]");
    }
    ag.link.rate_hz = ov_.link_rate_hz.value_or(al.link().rate_hz());
    if (ag.link.rate_hz < 0) return Bad("--link-rate", "must be >= 0 (0: no limit)");
    {
      auto v = Positive(ov_.retry_s, al.retry_s(), agent::ControllerOptions{}.retry_s, "--retry", map_.At("agents"), "agents.retry_s");
      if (!v.ok()) return v.status();
      ag.controller.retry_s = *v;
      v = Positive(ov_.latch_timeout_s, al.latch_timeout_s(), world::AgentOptions{}.latch_timeout_s, "--latch-timeout", map_.At("agents"),
                   "agents.latch_timeout_s");
      if (!v.ok()) return v.status();
      ag.latch_timeout_s = *v;
      ag.controller.contact_timeout_s = *v;  // a participant waits for the offer as long as the world does
    }
    const std::string protocol = ov_.protocol.value_or(al.protocol().empty() ? "plain" : al.protocol());
    if (protocol != "plain" && protocol != "locked") {
      return Bad(ov_.protocol ? "--protocol" : map_.At("agents"),
                 "unknown protocol \"" + protocol + "\" (plain or locked)");
    }
    ag.controller.locked = protocol == "locked";
    if (ov_.unlink_rate_hz) {
      ag.unlink_rate_hz = *ov_.unlink_rate_hz;
    } else if (al.has_unlink_rate_hz()) {
      ag.unlink_rate_hz = al.unlink_rate_hz();
    }
    if (ag.unlink_rate_hz && !(*ag.unlink_rate_hz >= 0 && std::isfinite(*ag.unlink_rate_hz))) {
      return Bad(ov_.unlink_rate_hz ? "--unlink-rate" : map_.At("agents"), "the unlink rate must be >= 0");
    }
    return Status::Ok();
  }

  // The interventions: the scenario's, or a schedule file's; some of their
  // times set by the command line (a sweep).
  Status Interventions(SimSetup& setup) const {
    pb::Schedule written;
    std::optional<Parsed<pb::Schedule>> file;
    if (!ov_.schedule_path.empty()) {
      auto f = LoadTextproto<pb::Schedule>(ov_.schedule_path);
      if (!f.ok()) return f.status();
      file = std::move(f).value();
      written = file->message;
    } else {
      *written.mutable_intervention() = sc_.intervention();
    }
    for (const auto& [index, at_s] : ov_.intervention_at_s) {
      if (index < 0 || index >= written.intervention_size()) {
        return Bad("intervention." + std::to_string(index) + ".at_s",
                   "the schedule has " + std::to_string(written.intervention_size()) + " interventions (0-based)");
      }
      written.mutable_intervention(index)->set_at_s(at_s);
    }
    const SourceMap map = file ? file->map() : map_;
    auto list = InterventionsFromProto(written.intervention(), map, setup.agent.modules, setup.agent.link,
                                       ScheduleForm::kWritten);
    if (!list.ok()) return list.status();
    setup.agent.interventions = std::move(list).value();
    return Status::Ok();
  }

  // The world the agents meet in.
  Status World(SimSetup& setup) const {
    world::AgentOptions& ag = setup.agent;
    const std::string world_name = ov_.world.value_or(sc_.world().empty() ? "well-mixed" : sc_.world());
    if (world_name != "well-mixed" && world_name != "tank") {
      return Bad(ov_.world ? "--world" : map_.At("world"), "unknown world \"" + world_name + "\" (well-mixed or tank)");
    }
    if (world_name == "tank") {
      if (ov_.level == "micro" || (!ov_.level && sc_.level() == "micro")) {
        return Bad(ov_.level ? "--level" : map_.At("level"),
                   "the tank moves robot controllers: it needs the agent level, not \"micro\"");
      }
      if (setup.target.connectors() != 4) {
        return Bad(ov_.world ? "--world" : map_.At("world"),
                   "the tank's Lily modules are square (N = 4): a target of modules with N = " +
                       std::to_string(setup.target.connectors()) + " cannot be built there (use the well-mixed world)");
      }
      setup.agents = true;
      setup.tank = true;
      pb::Tank tp = sc_.tank();
      if (!ov_.flow_path.empty()) tp.set_flow_file(std::filesystem::absolute(ov_.flow_path).string());
      auto tc = TankFromProto(tp, map_.Nested("tank"), path_);
      if (!tc.ok()) return tc.status();
      setup.tank_config = std::move(tc).value();
      if (ov_.duration_s) {
        if (!(*ov_.duration_s > 0)) return Bad("--duration", "must be > 0");
        setup.tank_config.duration_s = *ov_.duration_s;
        setup.tank_config.resolved.set_duration_s(*ov_.duration_s);
      }
      const TankConfig& t = setup.tank_config;
      if (ag.modules > world::MaxModules(t.setup.model)) {
        return Bad(ov_.modules ? "--modules" : map_.At("modules"),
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
    } else if (ov_.duration_s || !ov_.flow_path.empty()) {
      return Bad(ov_.duration_s ? "--duration" : "--flow",
                 "only the tank world (--world tank) has a duration and a flow");
    }
    return Status::Ok();
  }

  // The process swarm and the stop condition.
  Status Swarm(SimSetup& setup) const {
    const pb::Swarm& sw = sc_.swarm();
    SwarmOptions& so = setup.swarm;
    {
      auto v = Positive(ov_.real_time_factor, sw.real_time_factor(), SwarmOptions{}.real_time_factor, "--rtf", map_.At("swarm"),
                        "swarm.real_time_factor");
      if (!v.ok()) return v.status();
      so.real_time_factor = *v;
      v = Positive(ov_.discovery_timeout_s, sw.discovery_timeout_s(), SwarmOptions{}.discovery_timeout_s, "--discovery-timeout", map_.At("swarm"),
                   "swarm.discovery_timeout_s");
      if (!v.ok()) return v.status();
      so.discovery_timeout_s = *v;
      if (sw.liveliness_lease_s() != 0) {
        v = Positive(std::nullopt, sw.liveliness_lease_s(), 1.0, "", map_.At("swarm"), "swarm.liveliness_lease_s");
        if (!v.ok()) return v.status();
      }
    }
    so.robots_per_process =
        ov_.robots_per_process.value_or(sw.robots_per_process() ? static_cast<int>(sw.robots_per_process()) : 1);
    if (so.robots_per_process < 1) return Bad("--robots-per-process", "must be >= 1");
    // Past a few dozen processes discovery starves the processes that assert
    // liveliness; a short lease then declares live robots dead.
    const int processes = (setup.micro.modules + so.robots_per_process - 1) / so.robots_per_process;
    so.liveliness_lease_s = sw.liveliness_lease_s() > 0 ? sw.liveliness_lease_s() : (processes > 32 ? 10.0 : 1.0);
    const std::string discovery = ov_.discovery.value_or(sw.discovery().empty() ? "auto" : sw.discovery());
    if (discovery != "auto" && discovery != "all" && discovery != "hub") {
      return Bad(ov_.discovery ? "--discovery" : map_.At("swarm"),
                 "unknown discovery \"" + discovery + "\" (auto, all or hub)");
    }
    so.hub = discovery == "hub" || (discovery == "auto" && processes > kHubAbove);
    so.domain_id = ov_.domain_id.value_or(sw.domain_id());
    if (so.domain_id > 232) return Bad(ov_.domain_id ? "--domain" : map_.At("swarm"), "a DDS domain id lies in 0..232");
    so.target_yield = ov_.target_yield.value_or(static_cast<int>(sc_.stop().target_yield()));
    const int most = setup.micro.modules / setup.target.size();
    if (so.target_yield < 0 || so.target_yield > most) {
      return Bad(ov_.target_yield ? "--target-yield" : map_.At("stop"),
                 "target yield " + std::to_string(so.target_yield) + " is more than " +
                     std::to_string(setup.micro.modules) + " modules allow (" + std::to_string(most) + ")");
    }
    so.pose_rate_hz = ov_.pose_rate_hz.value_or(sw.pose_rate_hz() != 0 ? sw.pose_rate_hz() : 10.0);
    if (!(so.pose_rate_hz > 0 && so.pose_rate_hz <= 100)) {
      return Bad(ov_.pose_rate_hz ? "--pose-rate" : map_.At("swarm"), "the pose rate lies in (0, 100] per second");
    }
    so.late_hop_s = ov_.late_hop_ms.value_or(sw.late_hop_ms() != 0 ? sw.late_hop_ms() : run_defaults::kLateHopS * 1e3) / 1e3;
    if (!(so.late_hop_s > 0 && so.late_hop_s <= 3600)) {
      return Bad(ov_.late_hop_ms ? "--late-hop-ms" : map_.At("swarm"),
                 "swarm.late_hop_ms must be > 0 and at most 3600000 (an hour)");
    }
    so.security = ov_.secure.value_or(sw.security());
    if (!sw.time().empty() && sw.time() != "real" && sw.time() != "virtual") {
      return Bad(map_.At("swarm"), "unknown swarm.time \"" + sw.time() + "\" (real or virtual)");
    }
    so.virtual_time = ov_.virtual_time.value_or(sw.time() == "virtual");
    const std::string restart = ov_.restart.value_or(sw.restart());
    if (!restart.empty() && restart != "never" && restart != "fresh") {
      return Bad(ov_.restart ? "--restart" : map_.At("swarm"), "unknown swarm.restart \"" + restart + "\" (never or fresh)");
    }
    so.restart = restart == "fresh";
    if (so.restart && so.virtual_time) {
      return Bad(ov_.restart ? "--restart" : map_.At("swarm"),
                 "restart \"fresh\" needs real time: in virtual time the world grants time to a fixed set of processes");
    }
    so.time_limit_s = ov_.time_limit_s.value_or(sc_.stop().time_limit_s());
    if (so.time_limit_s < 0) return Bad(ov_.time_limit_s ? "--time-limit" : map_.At("stop"), "must be >= 0 (0: none)");
    return Status::Ok();
  }

 private:
  static Status Bad(const std::string& where, const std::string& what) {
    return Status::InvalidArgument(where + ": " + what);
  }

  // A positive quantity: from its flag, else from the file (0 there: not
  // given, the default), checked as strictly wherever it came from.
  static StatusOr<double> Positive(std::optional<double> flag, double file, double fallback, const char* flag_name,
                                   const std::string& field, const char* what) {
    const double v = flag.value_or(file == 0 ? fallback : file);
    if (!(v > 0) || !std::isfinite(v)) {
      return Bad(flag ? std::string(flag_name) : field, std::string(what) + " must be a positive number, not " +
                                                            (std::isnan(v) ? std::string("NaN") : Num(v)));
    }
    return v;
  }

  const std::string& path_;
  const SimOverrides& ov_;
  const pb::Scenario& sc_;
  const SourceMap& map_;
};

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
  setup.scenario_path = scenario_path;
  const SetupLoader load(scenario_path, ov, sc, map);
  if (Status st = load.Rulesets(setup); !st.ok()) return st;
  if (Status st = load.Ensemble(setup); !st.ok()) return st;
  if (Status st = load.Agents(setup); !st.ok()) return st;
  if (Status st = load.Interventions(setup); !st.ok()) return st;
  if (Status st = load.World(setup); !st.ok()) return st;
  if (Status st = load.Swarm(setup); !st.ok()) return st;
  return setup;
}

}  // namespace flotilla::deploy
