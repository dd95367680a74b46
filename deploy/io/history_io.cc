#include "deploy/io/history_io.h"

#include "deploy/io/atomic_file.h"
#include "deploy/io/schedule_io.h"
#include "deploy/io/textproto.h"

namespace flotilla::deploy {

namespace {

void Put(pb::Label* m, synth::Label l) {
  m->set_a(l.a);
  m->set_n(l.n);
}
synth::Label Get(const pb::Label& m) { return {m.a(), static_cast<uint16_t>(m.n())}; }

}  // namespace

Status WriteHistoryFile(const std::string& path, const pb::Ruleset& ruleset, const std::vector<HistoryRun>& runs) {
  pb::HistoryFile file;
  *file.mutable_ruleset() = ruleset;
  for (const HistoryRun& r : runs) {
    pb::RunHistory* rh = file.add_run();
    rh->set_run(r.run);
    rh->set_modules(static_cast<uint32_t>(r.history.modules));
    rh->set_end_time_s(r.history.end_time_s);
    for (const world::Application& a : r.history.applications) {
      pb::Application* m = rh->add_application();
      m->set_txn(a.txn);
      m->set_kind(a.kind == world::AppKind::kLink     ? pb::Rule::LINK
                  : a.kind == world::AppKind::kUpdate ? pb::Rule::UPDATE
                                                      : pb::Rule::UNLINK);
      m->set_rule(a.rule);
      m->set_swapped(a.swapped);
      m->set_robot_c(a.robot_c);
      m->set_slot_c(static_cast<uint32_t>(a.slot_c));
      m->set_robot_p(a.robot_p);
      m->set_slot_p(static_cast<uint32_t>(a.slot_p));
      Put(m->mutable_before_c(), a.before_c);
      Put(m->mutable_after_c(), a.after_c);
      Put(m->mutable_before_p(), a.before_p);
      Put(m->mutable_after_p(), a.after_p);
      m->set_t_c(a.t_c);
      m->set_t_p(a.t_p);
    }
    for (const world::BondLoss& b : r.history.losses) {
      pb::BondLoss* m = rh->add_loss();
      m->set_t(b.t);
      m->set_robot_a(static_cast<uint32_t>(b.robot_a));
      m->set_slot_a(static_cast<uint32_t>(b.slot_a));
      m->set_robot_b(static_cast<uint32_t>(b.robot_b));
      m->set_slot_b(static_cast<uint32_t>(b.slot_b));
    }
    for (const world::RobotDeath& x : r.history.deaths) {
      pb::LabelReset* m = rh->add_death();
      m->set_t(x.t);
      m->set_robot(static_cast<uint32_t>(x.robot));
    }
    for (const world::LabelReset& x : r.history.resets) {
      pb::LabelReset* m = rh->add_reset();
      m->set_t(x.t);
      m->set_robot(static_cast<uint32_t>(x.robot));
    }
    for (const world::AppliedIntervention& x : r.history.interventions) {
      pb::AppliedIntervention* m = rh->add_intervention();
      m->set_t(x.t);
      m->set_index(static_cast<uint32_t>(x.index));
      *m->mutable_intervention() = InterventionToProto(x.what);
      m->set_description(x.what.Describe());
    }
  }
  std::string bytes;
  if (!file.SerializeToString(&bytes)) return Status::Internal(path + ": could not serialize the history");
  return WriteFileAtomically(path, bytes);
}

StatusOr<LoadedHistory> LoadHistoryFile(const std::string& path) {
  auto bytes = ReadFile(path);
  if (!bytes.ok()) return bytes.status();
  return ParseHistoryFile(path, *bytes);
}

StatusOr<LoadedHistory> ParseHistoryFile(const std::string& path, const std::string& bytes) {
  // An empty message parses from anything empty: a history has its ruleset.
  pb::HistoryFile file;
  if (bytes.empty() || !file.ParseFromString(bytes) || !file.has_ruleset()) {
    return Status::InvalidArgument(path + ": " + (bytes.empty() ? "an empty file, " : "") +
                                   "not a flotilla history (history.pb) nor a recording (MCAP), or truncated; "
                                   "flotilla check takes a run folder's history.pb or recording.mcap");
  }
  auto rs = RulesetFromProto(file.ruleset(), SourceMap(path + " (ruleset)", nullptr, nullptr));
  if (!rs.ok()) return rs.status();
  LoadedHistory out{std::move(rs).value(), {}};
  for (const pb::RunHistory& rh : file.run()) {
    HistoryRun r;
    r.run = rh.run();
    // A history's tables are sized by its modules: a count no swarm has is
    // not a history (the checker reports robots beyond it, record by record).
    if (rh.modules() == 0 || rh.modules() > kMaxHistoryModules) {
      return Status::InvalidArgument(path + ": run " + std::to_string(rh.run()) + " has " +
                                     std::to_string(rh.modules()) + " modules (1 to " +
                                     std::to_string(kMaxHistoryModules) + ")");
    }
    r.history.modules = static_cast<int>(rh.modules());
    r.history.end_time_s = rh.end_time_s();
    for (const pb::Application& m : rh.application()) {
      world::Application a;
      a.txn = m.txn();
      a.kind = m.kind() == pb::Rule::LINK     ? world::AppKind::kLink
               : m.kind() == pb::Rule::UPDATE ? world::AppKind::kUpdate
                                              : world::AppKind::kUnlink;
      a.rule = m.rule();
      a.swapped = m.swapped();
      a.robot_c = m.robot_c();
      a.slot_c = static_cast<int>(m.slot_c());
      a.robot_p = m.robot_p();
      a.slot_p = static_cast<int>(m.slot_p());
      a.before_c = Get(m.before_c());
      a.after_c = Get(m.after_c());
      a.before_p = Get(m.before_p());
      a.after_p = Get(m.after_p());
      a.t_c = m.t_c();
      a.t_p = m.t_p();
      r.history.applications.push_back(a);
    }
    for (const pb::BondLoss& b : rh.loss()) {
      r.history.losses.push_back({b.t(), static_cast<int>(b.robot_a()), static_cast<int>(b.slot_a()),
                                  static_cast<int>(b.robot_b()), static_cast<int>(b.slot_b())});
    }
    for (const pb::LabelReset& x : rh.reset()) r.history.resets.push_back({x.t(), static_cast<int>(x.robot())});
    for (const pb::LabelReset& x : rh.death()) r.history.deaths.push_back({x.t(), static_cast<int>(x.robot())});
    for (const pb::AppliedIntervention& m : rh.intervention()) {
      const std::string where = path + ": run " + std::to_string(rh.run()) + ", intervention " + std::to_string(m.index());
      auto x = InterventionFromProto(m.intervention(), where, r.history.modules, {}, ScheduleForm::kResolved);
      if (!x.ok()) return x.status();
      r.history.interventions.push_back({m.t(), static_cast<int>(m.index()), std::move(x).value()});
    }
    out.runs.push_back(std::move(r));
  }
  return out;
}

}  // namespace flotilla::deploy
