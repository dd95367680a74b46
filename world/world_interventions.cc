// Interventions as the world carries them out (docs/interventions.md): the
// schedule's, each at its simulated time, and live ones (signed run
// controls) when they come, in virtual time between rounds. Each goes into
// the history and the report and onto flotilla_intervention; a kill gives
// up every robot of the processes it names, for good. The agents change
// their links themselves: from the plan for the schedule, from the world's
// sample for a live one.
#include "world/world_host_core.h"

namespace flotilla::world::host {

void Host::Intervene() {
  const int index = static_cast<int>(next_intervention_++);
  Carry(index, c_.interventions[static_cast<size_t>(index)],
        static_cast<size_t>(index) < c_.intervention_wire.size() ? c_.intervention_wire[static_cast<size_t>(index)]
                                                                 : std::string());
}

void Host::OnLiveIntervention(const flotilla_dds_RunControl& s) {
  if (!c_.parse_intervention) {
    rejected_.Count("run control", "this world takes no live intervention");
    return;
  }
  if (!running_) {
    rejected_.Count("run control", "an intervention before the clock runs");
    return;
  }
  const int index = static_cast<int>(c_.interventions.size() + live_.size() + pending_live_.size());
  auto x = c_.parse_intervention(s.intervention._buffer, s.intervention._length, index);
  if (!x.ok()) {
    spdlog::warn("a live intervention refused: {}", x.status().message());
    rejected_.Count("run control", "an intervention that does not hold");
    return;
  }
  pending_live_.push_back(std::move(x).value());
  // Real time: now. Virtual time: between rounds (CarryLive), so that no
  // round runs half under it.
  if (!c_.virtual_time) CarryLive();
}

void Host::CarryLive() {
  for (LiveIntervention& x : pending_live_) {
    const int index = static_cast<int>(c_.interventions.size() + live_.size());
    x.what.at_s = ToS(sim_);
    live_.push_back(x.what);
    Carry(index, x.what, x.wire);
    ++vt_.live_written;
  }
  pending_live_.clear();
}

void Host::Carry(int index, const agent::Intervention& x, const std::string& wire) {
  spdlog::info("intervention {} at {:.3f} s: {}", index, ToS(sim_), x.Describe());
  recorder_.OnIntervention(ToS(sim_), index, x);
  PublishIntervention(index, wire);
  if (x.kind != agent::Intervention::Kind::kKill) return;
  for (int robot = 0; robot < c_.modules; robot += c_.robots_per_host) {
    // A process dies with all its robots: kill it if it hosts one named.
    const int last = std::min(c_.modules, robot + c_.robots_per_host) - 1;
    for (int r = robot; r <= last; ++r) {
      if (x.robots.Has(static_cast<uint32_t>(r))) {
        KillProcessOf(r, sim_);
        break;
      }
    }
  }
}

void Host::PublishIntervention(int index, const std::string& wire) {
  if (wire.empty()) return;  // a world started without the observers' copy
  flotilla_dds_InterventionEvent e{};
  e.run_id = c_.run_id;
  e.index = static_cast<uint32_t>(index);
  e.sim_time_ns = sim_;
  e.intervention._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(wire.data()));
  e.intervention._length = e.intervention._maximum = static_cast<uint32_t>(wire.size());
  e.intervention._release = false;
  if (const dds_return_t rc = dds_write(intervention_w_.get(), &e); rc != DDS_RETCODE_OK) {
    spdlog::warn("cannot write intervention {}: {}", index, dds_strretcode(rc));
  }
}

void Host::KillProcessOf(int robot, int64_t now) {
  const int host = HostOf(static_cast<uint32_t>(robot));
  const int first = host * c_.robots_per_host, last = std::min(c_.modules, first + c_.robots_per_host);
  for (int r = first; r < last; ++r) {
    killed_[r] = 1;
    if (!table_.alive(r)) continue;
    spdlog::warn("robot {} killed by an intervention: its latches are released", r);
    r_.killed.push_back(r);
    GiveUp(r, now);
  }
  if (c_.virtual_time) vt_.hosts[static_cast<size_t>(host)].doomed = true;
}

}  // namespace flotilla::world::host
