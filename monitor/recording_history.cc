#include "monitor/recording_history.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include "monitor/recorder.h"
#include "world/assemblies.h"
#include "world/run_recorder.h"

namespace flotilla::monitor {

StatusOr<pb::RunPlan> PlanOfRecording(const McapReader& r) {
  const auto ch = r.ChannelByTopic(topics::kRun);
  if (!ch) return Status::InvalidArgument("it holds no run plan (" + std::string(topics::kRun) + "): not a flotilla recording");
  std::optional<pb::RunPlan> plan;
  const std::set<uint16_t> only = {*ch};
  if (Status st = r.Read(0, UINT64_MAX, [&](const mcap::Message& m) {
        pb::RunPlan p;
        if (p.ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) plan = std::move(p);
        return false;
      }, &only);
      !st.ok()) {
    return st;
  }
  if (!plan) return Status::DataLoss("its run plan is missing or does not parse");
  return *plan;
}

namespace {

// The interventions the recording heard, in time order: each the plan's at
// its place (one that names no place in it is not this run's).
Status InterventionsOf(const McapReader& r, const std::vector<agent::Intervention>& schedule, const LiveReader& live,
                       world::History& h) {
  const auto ch = r.ChannelByTopic(topics::kIntervention);
  if (!ch) return Status::Ok();
  std::set<uint32_t> heard;
  Status st = r.ForEach([&](const mcap::Message& m) {
    pb::AppliedIntervention x;
    if (m.channel_id != *ch || !x.ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) return true;
    if (!std::isfinite(x.t()) || !heard.insert(x.index()).second) return true;
    if (x.index() < schedule.size()) {
      h.interventions.push_back({x.t(), static_cast<int>(x.index()), schedule[x.index()]});
    } else if (live) {
      auto what = live(x.intervention());
      if (!what.ok()) return true;  // not one a run would carry out
      what->at_s = x.t();
      h.interventions.push_back({x.t(), static_cast<int>(x.index()), *what});
    }
    return true;
  });
  std::stable_sort(h.interventions.begin(), h.interventions.end(),
                   [](const world::AppliedIntervention& a, const world::AppliedIntervention& b) { return a.t < b.t; });
  return st;
}

}  // namespace

StatusOr<world::History> HistoryFromRecording(const McapReader& r, const synth::Ruleset& rules,
                                              const synth::Target& target, int modules,
                                              const std::vector<agent::Intervention>& schedule,
                                              const LiveReader& live) {
  const auto ch = r.ChannelByTopic(topics::kRuleEvent);
  world::RunRecorder rec(rules, modules, true);
  // No bonds are known here: the stale-label count it keeps is not used.
  const world::Assemblies none(target, modules);
  double end = 0;
  std::set<std::tuple<uint32_t, uint64_t, uint64_t, uint32_t, uint32_t, uint32_t, int64_t>> heard;
  if (ch) {
    // File order is the order the events were heard, as the world heard them.
    Status st = r.ForEach([&](const mcap::Message& m) {
      if (m.channel_id != *ch) return true;
      pb::RuleEvent e;
      if (!e.ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) return true;
      if (e.robot() >= static_cast<uint32_t>(modules)) return true;
      // A repeat is a writer's durable history, delivered again after a new
      // match: the same robot, sequence number, transaction, connector and
      // time (a process started again counts its sequence numbers from the
      // start, so the number alone would take its new events for repeats).
      if (!heard.insert({e.robot(), e.seq(), e.txn(), e.kind(), e.slot(), e.peer(), e.sim_time_ns()}).second) {
        return true;
      }
      const double t = static_cast<double>(e.sim_time_ns()) * 1e-9;
      end = std::max(end, t);
      const int robot = static_cast<int>(e.robot());
      const int peer = e.peer() < static_cast<uint32_t>(modules) ? static_cast<int>(e.peer()) : -1;
      switch (e.kind()) {
        case 0:
        case 1:
        case 2: {
          agent::Effects::Applied ap;
          ap.txn = e.txn();
          ap.kind = static_cast<agent::TxnKind>(e.kind());
          ap.rule = e.rule();
          ap.swapped = e.swapped();
          ap.coordinator = e.coordinator();
          ap.slot = static_cast<int>(e.slot());
          ap.before = {e.before_a(), static_cast<uint16_t>(e.before_n())};
          ap.after = {e.after_a(), static_cast<uint16_t>(e.after_n())};
          rec.OnApplied(robot, peer, ap, t, none);
          break;
        }
        case 3: rec.OnReset(t, robot); break;
        case 4:
          if (peer >= 0) rec.OnBondLost(t, robot, static_cast<int>(e.slot()), peer, static_cast<int>(e.before_n()));
          break;
        case 5: rec.OnDeath(t, robot); break;
        case 6: rec.OnReset(t, robot); break;  // its process started again
        default: break;
      }
      return true;
    });
    if (!st.ok()) return st;
  }
  world::History h = rec.TakeHistory();
  h.end_time_s = end;
  std::stable_sort(h.applications.begin(), h.applications.end(),
                   [](const world::Application& a, const world::Application& b) { return a.t_c < b.t_c; });
  std::stable_sort(h.losses.begin(), h.losses.end(),
                   [](const world::BondLoss& a, const world::BondLoss& b) { return a.t < b.t; });
  std::stable_sort(h.resets.begin(), h.resets.end(),
                   [](const world::LabelReset& a, const world::LabelReset& b) { return a.t < b.t; });
  std::stable_sort(h.deaths.begin(), h.deaths.end(),
                   [](const world::RobotDeath& a, const world::RobotDeath& b) { return a.t < b.t; });
  if (Status st = InterventionsOf(r, schedule, live, h); !st.ok()) return st;
  return h;
}

}  // namespace flotilla::monitor
