// Interventions in an agent process (docs/interventions.md): the
// schedule's kill, at its simulated time (the process dies as a killed
// process does, without a word on the bus; the world gives its robots up
// at the same time), and live interventions as the world carried them out.
#include <signal.h>

#include "agent/robot_host_core.h"

namespace flotilla::agent::host {

int64_t Host::KillNs(double after_s) const {
  int64_t t = INT64_MAX;
  for (int i = 0; i < count_; ++i) {
    const std::optional<double> k = KillTime(c_.interventions, static_cast<uint32_t>(first_ + i), after_s);
    if (k) t = std::min(t, ToNs(*k));
  }
  return t;
}

void Host::Die(int64_t now) {
  spdlog::warn("killed by an intervention at {:.3f} s (simulated): this process dies now", ToS(now));
  spdlog::default_logger()->flush();
  raise(SIGKILL);
  std::_Exit(128 + SIGKILL);  // not reached
}

void Host::TakeInterventions() {
  bus::TakeLoaned<flotilla_dds_InterventionEvent>(intervention_r_.get(), [&](const flotilla_dds_InterventionEvent& e,
                                                                             const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    if (e.run_id != c_.run_id || !FromWorld(intervention_s_.Of(info.publication_handle))) {
      rejected_.Count("intervention", "not from this run's world");
      return;
    }
    if (e.index < c_.interventions.size()) return;  // the schedule's: from the plan, at its time
    if (!live_seen_.insert(e.index).second) return;  // heard again after a new match
    ++live_in_;
    auto x = c_.parse_intervention ? c_.parse_intervention(e.intervention._buffer, e.intervention._length)
                                   : StatusOr<Intervention>(Status::InvalidArgument("no reader"));
    if (!x.ok()) {
      rejected_.Count("intervention", "does not hold");
      return;
    }
    x->at_s = ToS(e.sim_time_ns);
    spdlog::info("live intervention {} at {:.3f} s: {}", e.index, x->at_s, x->Describe());
    link_schedule_.Add(*x);
    if (x->kind != Intervention::Kind::kKill) return;
    // A process started again hears the live kills before it (the topic is
    // durable): the one that killed its predecessor is not its own.
    if (c_.restarted && (!running_ || e.sim_time_ns <= started_ns_)) return;
    for (int i = 0; i < count_; ++i) {
      if (x->robots.Has(static_cast<uint32_t>(first_ + i))) kill_ns_ = std::min(kill_ns_, e.sim_time_ns);
    }
  });
}

bool Host::WaitForInterventions(uint32_t want, int64_t deadline) {
  for (;;) {
    TakeInterventions();
    if (live_in_ >= want) return true;
    if (WallNs() > deadline) {
      spdlog::error("virtual time: the round waits for {} live interventions after {:.0f} s", want - live_in_,
                    ToS(kRoundWaitNs));
      return false;
    }
    dds_waitset_wait(round_ws_.get(), nullptr, 0, kPollNs);
  }
}

}  // namespace flotilla::agent::host
