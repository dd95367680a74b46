#include "world/world_host_core.h"

namespace flotilla::world::host {

void Host::TakeControl() {
  bus::TakeLoaned<flotilla_dds_RunControl>(control_r_.get(), [&](const flotilla_dds_RunControl& s,
                                                                 const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    if (s.run_id != c_.run_id) {
      rejected_.Count("run control", "of another run");
      return;
    }
    const bus::Sender* from = control_s_.Of(info.publication_handle);
    if (!from || (from->id.role != bus::Role::kLauncher && from->id.role != bus::Role::kMonitor)) {
      rejected_.Count("run control", "not from the launcher or a monitor");
      return;
    }
    if (!control_) {
      rejected_.Count("run control", "the world has no control key");
      return;
    }
    if (const char* why = control_->Check(from->participant, s)) {
      rejected_.Count("run control", why);
      return;
    }
    if (s.command == bus::kObserverReady) {
      std::array<uint8_t, 16> id{};
      std::memcpy(id.data(), from->participant.v, id.size());
      if (ready_observers_.insert(id).second) spdlog::info("a monitor of the run is ready");
    }
    OnCommand(s);
  });
}

void Host::OnCommand(const flotilla_dds_RunControl& s) {
  const int64_t wall = bus::MonotonicNs();
  switch (s.command) {
    case bus::kStop: stop_requested_ = true; return;
    case bus::kObserverReady: return;
    case bus::kIntervene: OnLiveIntervention(s); return;
    case bus::kPause:
      if (!running_ || paused_) return;
      paused_ = true;
      clock_ = clock_.Then(wall, 0);
      spdlog::info("paused at {:.3f} s simulated", ToS(clock_.anchor_sim_ns));
      break;
    case bus::kResume:
      if (!running_ || !paused_) return;
      paused_ = false;
      clock_ = clock_.Then(wall, factor_);
      spdlog::info("resumed at {:.3f} s simulated, {}x", ToS(clock_.anchor_sim_ns), factor_);
      break;
    case bus::kSetFactor:
      if (!(s.real_time_factor > 0) || !(s.real_time_factor <= bus::kMaxRealTimeFactor)) {
        spdlog::warn("ignored a real-time factor of {} (it lies in (0, {}])", s.real_time_factor,
                     bus::kMaxRealTimeFactor);
        return;
      }
      factor_ = s.real_time_factor;
      if (running_ && !paused_) clock_ = clock_.Then(wall, factor_);
      spdlog::info("real-time factor {}x", factor_);
      break;
    default: spdlog::warn("ignored an unknown run command {}", s.command); return;
  }
  // The environment may have run ahead of the new segment's start while
  // catching up; time must not go back for it.
  if (clock_.anchor_sim_ns < sim_) clock_.anchor_sim_ns = sim_;
  clock_changed_ = true;
}

}  // namespace flotilla::world::host
