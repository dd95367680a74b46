#include "deploy/io/schedule_io.h"

#include <cmath>

namespace flotilla::deploy {

pb::DelayModel DelayToProto(const agent::DelaySpec& d) {
  pb::DelayModel m;
  switch (d.kind) {
    case agent::DelaySpec::Kind::kConstant: m.set_kind(pb::DelayModel::CONSTANT); break;
    case agent::DelaySpec::Kind::kUniform: m.set_kind(pb::DelayModel::UNIFORM); break;
    case agent::DelaySpec::Kind::kNormal: m.set_kind(pb::DelayModel::NORMAL); break;
    case agent::DelaySpec::Kind::kExponential: m.set_kind(pb::DelayModel::EXPONENTIAL); break;
    case agent::DelaySpec::Kind::kSamples: m.set_kind(pb::DelayModel::SAMPLES); break;
  }
  m.set_a(d.a);
  m.set_b(d.b);
  for (double v : d.samples) m.add_samples(v);
  return m;
}

StatusOr<agent::DelaySpec> DelayFromProto(const pb::DelayModel& m) {
  agent::DelaySpec d;
  switch (m.kind()) {
    case pb::DelayModel::CONSTANT: d.kind = agent::DelaySpec::Kind::kConstant; break;
    case pb::DelayModel::UNIFORM: d.kind = agent::DelaySpec::Kind::kUniform; break;
    case pb::DelayModel::NORMAL: d.kind = agent::DelaySpec::Kind::kNormal; break;
    case pb::DelayModel::EXPONENTIAL: d.kind = agent::DelaySpec::Kind::kExponential; break;
    case pb::DelayModel::SAMPLES: d.kind = agent::DelaySpec::Kind::kSamples; break;
    default: return Status::InvalidArgument("kind " + std::to_string(m.kind()) + " is not a kind of delay");
  }
  d.a = m.a();
  d.b = m.b();
  d.samples.assign(m.samples().begin(), m.samples().end());
  if (Status st = agent::CheckDelay(d); !st.ok()) return st;
  return d;
}

namespace {

// The link an intervention sets: the base link with the fields it gives.
StatusOr<agent::LinkOptions> LinkOf(const pb::LinkChange& c, const agent::LinkOptions& base, ScheduleForm form,
                                    const std::string& where) {
  auto bad = [&](const std::string& what) { return Status::InvalidArgument(where + ": " + what); };
  agent::LinkOptions o = base;
  if (form == ScheduleForm::kResolved) {
    if (!c.delay().empty()) return bad("a run plan carries an intervention's delay typed, in delay_model");
    if (!c.has_loss() || !c.has_duplication() || !c.has_reordering() || !c.has_rate_hz()) {
      return bad("a run plan's link change sets every field");
    }
    auto d = DelayFromProto(c.delay_model());
    if (!d.ok()) return d.status().WithPrefix(where);
    o.delay = *d;
  } else {
    if (c.has_delay_model()) return bad("delay_model is a run plan's; write the delay as text (delay: \"const:2\")");
    if (!c.delay().empty()) {
      auto d = agent::ParseDelay(c.delay());
      if (!d.ok()) return d.status().WithPrefix(where);
      o.delay = *d;
    }
  }
  struct Prob {
    bool has;
    double v;
    double* out;
    const char* name;
  };
  for (const Prob& p : {Prob{c.has_loss(), c.loss(), &o.loss, "loss"},
                        Prob{c.has_duplication(), c.duplication(), &o.duplication, "duplication"},
                        Prob{c.has_reordering(), c.reordering(), &o.reordering, "reordering"}}) {
    if (!p.has) continue;
    if (!(p.v >= 0 && p.v <= 1)) return bad(std::string(p.name) + ": a probability lies in [0, 1]");
    *p.out = p.v;
  }
  if (c.has_rate_hz()) {
    if (!(c.rate_hz() >= 0 && std::isfinite(c.rate_hz()))) return bad("rate_hz must be >= 0 (0: no limit)");
    o.rate_hz = c.rate_hz();
  }
  return o;
}

}  // namespace

StatusOr<agent::Intervention> InterventionFromProto(const pb::Intervention& p, const std::string& where, int modules,
                                                    const agent::LinkOptions& base, ScheduleForm form) {
  auto bad = [&](const std::string& what) { return Status::InvalidArgument(where + ": " + what); };
  agent::Intervention x;
  if (!(std::isfinite(p.at_s()) && p.at_s() >= 0 && p.at_s() <= 1e12)) {
    return bad("at_s must be a number of simulated seconds >= 0");
  }
  x.at_s = p.at_s();
  auto robots = agent::RobotSet::Parse(p.robots(), modules);
  if (!robots.ok()) return robots.status().WithPrefix(where);
  x.robots = *robots;
  switch (p.action_case()) {
    case pb::Intervention::kLink: {
      auto o = LinkOf(p.link(), base, form, where);
      if (!o.ok()) return o.status();
      x.kind = agent::Intervention::Kind::kLink;
      x.link = *o;
      break;
    }
    case pb::Intervention::kRestoreLink:
      if (!p.restore_link()) return bad("restore_link: false does nothing; leave it out");
      x.kind = agent::Intervention::Kind::kRestoreLink;
      break;
    case pb::Intervention::kKill:
      if (!p.kill()) return bad("kill: false does nothing; leave it out");
      if (x.robots.all()) return bad("a kill names its robots (robots: \"3\"), not the whole swarm");
      x.kind = agent::Intervention::Kind::kKill;
      break;
    default: return bad("an intervention does something: link { ... }, restore_link: true or kill: true");
  }
  return x;
}

StatusOr<std::vector<agent::Intervention>> InterventionsFromProto(
    const google::protobuf::RepeatedPtrField<pb::Intervention>& list, const SourceMap& map, int modules,
    const agent::LinkOptions& base, ScheduleForm form) {
  std::vector<agent::Intervention> out;
  for (int i = 0; i < list.size(); ++i) {
    auto x = InterventionFromProto(list.Get(i), map.At("intervention", i), modules, base, form);
    if (!x.ok()) return x.status();
    out.push_back(*x);
  }
  agent::SortSchedule(out);
  return out;
}

StatusOr<std::vector<agent::Intervention>> LoadSchedule(const std::string& path, int modules,
                                                        const agent::LinkOptions& base) {
  auto parsed = LoadTextproto<pb::Schedule>(path);
  if (!parsed.ok()) return parsed.status();
  return InterventionsFromProto(parsed->message.intervention(), parsed->map(), modules, base, ScheduleForm::kWritten);
}

pb::Intervention InterventionToProto(const agent::Intervention& x) {
  pb::Intervention p;
  p.set_at_s(x.at_s);
  p.set_robots(x.robots.ToString());
  switch (x.kind) {
    case agent::Intervention::Kind::kLink: {
      pb::LinkChange* c = p.mutable_link();
      *c->mutable_delay_model() = DelayToProto(x.link.delay);
      c->set_loss(x.link.loss);
      c->set_duplication(x.link.duplication);
      c->set_reordering(x.link.reordering);
      c->set_rate_hz(x.link.rate_hz);
      break;
    }
    case agent::Intervention::Kind::kRestoreLink: p.set_restore_link(true); break;
    case agent::Intervention::Kind::kKill: p.set_kill(true); break;
  }
  return p;
}

}  // namespace flotilla::deploy
