#include "world/world_host_core.h"

namespace flotilla::world::host {

void Host::PublishClock(uint8_t state, uint8_t reason) {
  flotilla_dds_Clock k{};
  k.run_id = c_.run_id;
  k.sim_time_ns = running_ ? Now(bus::MonotonicNs()) : 0;
  k.real_time_factor = factor_;
  k.anchor_wall_ns = clock_.anchor_wall_ns;
  k.anchor_sim_ns = clock_.anchor_sim_ns;
  k.boot_id_hi = boot_.first;
  k.boot_id_lo = boot_.second;
  k.state = state;
  k.reason = reason;
  k.robots_alive = static_cast<uint32_t>(table_.alive_count());
  dds_write(clock_w_.get(), &k);
}

void Host::PublishWorldStatus(uint8_t state, uint8_t reason) {
  flotilla_dds_WorldStatus s{};
  s.run_id = c_.run_id;
  s.sim_time_ns = sim_;
  s.state = state;
  s.reason = reason;
  s.real_time_factor = factor_;
  s.robots_expected = static_cast<uint32_t>(c_.modules);
  s.robots_discovered = static_cast<uint32_t>(discovered_);
  s.robots_alive = static_cast<uint32_t>(table_.alive_count());
  s.yield = static_cast<uint32_t>(table_.assemblies().yield());
  s.max_yield = static_cast<uint32_t>(TargetYield());
  s.encounters = r_.encounters;
  s.contacts = table_.contacts();
  s.links = table_.links();
  s.unlinks = table_.unlinks();
  s.wrong_structures = table_.assemblies().wrong_structures();
  s.bonds_lost = recorder_.bonds_lost();
  s.timeout_releases = r_.timeout_releases;
  s.stale_firings = recorder_.stale_firings();
  s.label_resets = recorder_.resets();
  s.hops = hops_;
  s.late_hops = late_hops_;
  s.halves = recorder_.halves();
  dds_write(wstatus_w_.get(), &s);
}

void Host::PublishPoses() {
  if (!env_->Poses(poses_)) return;
  const int64_t wall = bus::MonotonicNs();
  for (size_t first = 0; first < poses_.size(); first += bus::kPoseBlock) {
    flotilla_dds_PoseBlock b{};
    b.first_robot = static_cast<uint32_t>(first);
    b.count = static_cast<uint16_t>(std::min<size_t>(bus::kPoseBlock, poses_.size() - first));
    b.sim_time_ns = sim_;
    b.wall_ns = wall;
    for (int k = 0; k < b.count; ++k) {
      b.x_m[k] = poses_[first + k].x_m;
      b.y_m[k] = poses_[first + k].y_m;
      b.yaw_rad[k] = poses_[first + k].yaw_rad;
    }
    dds_write(pose_w_.get(), &b);
  }
}

WorldReport Host::Finish(WorldEnd end) {
  // No relay may run past here; Cyclone waits for one in progress.
  dds_set_listener(relay_r_.get(), nullptr);
  r_.relayed = relayed_.load();
  if (running_) {
    // Rule events already on their way belong to the run.
    TakeEvents();
    ApplyLateEvents();
    r_.wall_s = ToS(bus::MonotonicNs() - epoch_);
  }
  r_.end = end;
  r_.rejected = rejected_.counts();
  r_.sim_s = ToS(sim_);
  r_.final_yield = table_.assemblies().yield();
  r_.max_yield = table_.alive_count() / c_.target->size();
  r_.target_yield = TargetYield();
  // Robots the schedule killed were meant to go: only losses lower the target.
  const int planned = c_.modules - static_cast<int>(r_.killed.size());
  r_.target_lowered = c_.target_yield == 0 && r_.target_yield < planned / c_.target->size();
  r_.contacts = table_.contacts();
  r_.links = table_.links();
  r_.unlinks = table_.unlinks();
  r_.wrong_structures = table_.assemblies().wrong_structures();
  r_.sample_time_s.push_back(ToS(sim_));
  r_.sample_yield.push_back(r_.final_yield);
  // The end's account goes out before the clock that ends the robots, so
  // that an observer hears the run end before any robot leaves.
  PublishWorldStatus(2, static_cast<uint8_t>(end));
  PublishClock(2, static_cast<uint8_t>(end));
  // Let the stop reach every robot before the participant goes.
  dds_wait_for_acks(clock_w_.get(), DDS_SECS(2));
  dds_wait_for_acks(wstatus_w_.get(), DDS_SECS(1));
  // What robots reported before the stop reached them (a reset after the
  // last latch release, a half in flight) belongs to the run too.
  if (running_) {
    dds_sleepfor(DDS_MSECS(50));  // one more hop for what was sent as the stop went out
    TakeEvents();
    ApplyLateEvents();
  }
  r_.bonds_lost = recorder_.bonds_lost();
  r_.label_resets = recorder_.resets();
  r_.stale_firings = recorder_.stale_firings();
  r_.halves = recorder_.halves();
  r_.history = recorder_.TakeHistory();
  r_.history.end_time_s = ToS(sim_);
  // Robots on one host share one clock, so coordinator time orders the
  // applications as they happened.
  std::stable_sort(r_.history.applications.begin(), r_.history.applications.end(),
                   [](const Application& a, const Application& b) { return a.t_c < b.t_c; });
  return std::move(r_);
}

}  // namespace flotilla::world::host
