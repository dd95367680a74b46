#include "deploy/report/sim_recording.h"

#include <cmath>

#include "deploy/report/run_description.h"
#include "deploy/io/run_plan.h"
#include "monitor/observations.h"

namespace flotilla::deploy {

namespace {
int64_t Ns(double t) { return static_cast<int64_t>(std::llround(t * 1e9)); }
}  // namespace

StatusOr<std::unique_ptr<SimRecording>> SimRecording::Create(const std::string& path, const SimSetup& s) {
  // The run's plan, as flotilla run would write it (no domain, no folder).
  const pb::RunPlan plan = MakeRunPlan(s, 0, 0, "");
  auto loaded = CheckRunPlan(plan, SourceMap("the run's plan", nullptr, nullptr));
  if (!loaded.ok()) return loaded.status();
  auto d = DescribeRun(*loaded);
  if (!d.ok()) return d.status();
  monitor::RecorderOptions o;
  o.path = path;
  // Simulated time stands in for wall time here: a snapshot every minute.
  o.snapshot_every_ns = 60'000'000'000;
  o.flush_every_ns = INT64_MAX;  // nothing to lose to a crash mid-run: chunks close by size
  auto r = monitor::Recorder::Create(o, *d, d->plan);
  if (!r.ok()) return r.status();
  return std::unique_ptr<SimRecording>(new SimRecording(std::move(d).value(), std::move(r).value()));
}

SimRecording::SimRecording(monitor::RunDescription d, std::unique_ptr<monitor::Recorder> r)
    : desc_(std::move(d)), recorder_(std::move(r)) {
  tracker_ = std::make_unique<monitor::Tracker>(desc_.ruleset, desc_.target, desc_.modules);
}

void SimRecording::OnRobot(double t, const world::TraceRobot& r) {
  pb::RobotStatus& s = batch_.statuses.emplace_back();
  s.set_robot_id(static_cast<uint32_t>(r.robot));
  s.set_label_a(r.label.a);
  s.set_label_n(r.label.n);
  s.set_latched_mask(r.latched);
  s.set_bonded_mask(r.bonded);
  s.set_connectors(static_cast<uint32_t>(desc_.ruleset.connectors()));
  s.set_sim_time_ns(Ns(t));
  s.set_seq(++seq_);
  s.set_busy(r.busy);
  s.set_committed(r.committed);
  s.set_aborted(r.aborted);
  for (int k = 0; k < world::kTraceSlots; ++k) {
    if (r.peer[k] < 0) continue;
    pb::Peer* p = s.add_peer();
    p->set_slot(static_cast<uint32_t>(k + 1));
    p->set_robot(static_cast<uint32_t>(r.peer[k]));
    p->set_peer_slot(static_cast<uint32_t>(r.peer_slot[k]));
  }
}

void SimRecording::OnApplied(double t, int robot, int peer, const agent::Effects::Applied& ap) {
  pb::RuleEvent& e = batch_.events.emplace_back();
  e.set_robot(static_cast<uint32_t>(robot));
  e.set_txn(ap.txn);
  e.set_kind(static_cast<uint32_t>(ap.kind));
  e.set_rule(ap.rule);
  e.set_swapped(ap.swapped);
  e.set_coordinator(ap.coordinator);
  e.set_slot(static_cast<uint32_t>(ap.slot));
  e.set_peer(peer >= 0 ? static_cast<uint32_t>(peer) : 0xFFFFFFFFu);
  e.set_before_a(ap.before.a);
  e.set_before_n(ap.before.n);
  e.set_after_a(ap.after.a);
  e.set_after_n(ap.after.n);
  e.set_sim_time_ns(Ns(t));
  batch_.event_unix_ns.push_back(Ns(t));
}

void SimRecording::OnReset(double t, int robot, synth::Label before) {
  pb::RuleEvent& e = batch_.events.emplace_back();
  e.set_robot(static_cast<uint32_t>(robot));
  e.set_kind(3);
  e.set_before_a(before.a);
  e.set_before_n(before.n);
  e.set_sim_time_ns(Ns(t));
  batch_.event_unix_ns.push_back(Ns(t));
}

void SimRecording::OnBondLost(double t, int a, int sa, int b, int sb) {
  pb::RuleEvent& e = batch_.events.emplace_back();
  e.set_robot(static_cast<uint32_t>(a));
  e.set_kind(4);
  e.set_slot(static_cast<uint32_t>(sa));
  e.set_peer(static_cast<uint32_t>(b));
  e.set_before_n(static_cast<uint32_t>(sb));
  e.set_sim_time_ns(Ns(t));
  batch_.event_unix_ns.push_back(Ns(t));
}

void SimRecording::OnTick(double t, const world::TraceWorld& w, const std::vector<world::Pose>& poses) {
  pb::WorldStatus& s = batch_.worlds.emplace_back();
  s.set_sim_time_ns(Ns(t));
  s.set_state(1);
  s.set_real_time_factor(desc_.real_time_factor);
  s.set_robots_expected(static_cast<uint32_t>(desc_.modules));
  s.set_robots_discovered(static_cast<uint32_t>(desc_.modules));
  s.set_robots_alive(static_cast<uint32_t>(w.alive));
  s.set_yield(static_cast<uint32_t>(w.yield));
  s.set_max_yield(static_cast<uint32_t>(w.max_yield));
  s.set_encounters(w.encounters);
  s.set_contacts(w.contacts);
  s.set_links(w.links);
  s.set_unlinks(w.unlinks);
  s.set_wrong_structures(w.wrong_structures);
  s.set_bonds_lost(w.bonds_lost);
  s.set_timeout_releases(w.timeout_releases);
  s.set_stale_firings(w.stale_firings);
  s.set_label_resets(w.label_resets);
  s.set_halves(w.halves);
  for (size_t first = 0; first < poses.size(); first += 32) {
    pb::PoseBlock& p = batch_.poses.emplace_back();
    p.set_first_robot(static_cast<uint32_t>(first));
    p.set_sim_time_ns(Ns(t));
    for (size_t k = first; k < std::min(poses.size(), first + 32); ++k) {
      p.add_x_m(poses[k].x_m);
      p.add_y_m(poses[k].y_m);
      p.add_yaw_rad(poses[k].yaw_rad);
    }
  }
  Flush(t);
}

// The batch through the tracker (the scene's colours, the snapshots'
// counts) and into the recording.
void SimRecording::Flush(double t) {
  if (!error_.ok()) {
    batch_.Clear();
    return;
  }
  batch_.wall_ns = batch_.unix_ns = Ns(t);
  for (const pb::WorldStatus& w : batch_.worlds) tracker_->OnWorldStatus(monitor::ToObs(w));
  for (const pb::RobotStatus& s : batch_.statuses) tracker_->OnRobotStatus(monitor::ToObs(s));
  for (size_t i = 0; i < batch_.events.size(); ++i) {
    tracker_->OnRuleEvent(monitor::ToObs(batch_.events[i], static_cast<double>(batch_.event_unix_ns[i]) * 1e-9));
  }
  for (const pb::PoseBlock& p : batch_.poses) {
    tracker_->OnPoses(static_cast<int>(p.first_robot()), {p.x_m().data(), static_cast<size_t>(p.x_m_size())},
                      {p.y_m().data(), static_cast<size_t>(p.y_m_size())},
                      {p.yaw_rad().data(), static_cast<size_t>(p.yaw_rad_size())});
  }
  tracker_->Settle();
  error_ = recorder_->Record(batch_, tracker_.get());
  batch_.Clear();
}

Status SimRecording::Close() {
  if (error_.ok() && (!batch_.statuses.empty() || !batch_.events.empty())) Flush(tracker_->now());
  const Status st = recorder_->Close();
  return error_.ok() ? st : error_;
}

}  // namespace flotilla::deploy
