// The run's schedule, as the world carries it out (docs/interventions.md):
// each intervention at its simulated time, into the history and the report;
// a kill gives up every robot of the processes it names, for good. The
// agents change their own links from the same plan at the same times.
#include "world/world_host_core.h"

namespace flotilla::world::host {

void Host::Intervene() {
  const int index = static_cast<int>(next_intervention_++);
  const agent::Intervention& x = c_.interventions[static_cast<size_t>(index)];
  spdlog::info("intervention {} at {:.3f} s: {}", index, ToS(sim_), x.Describe());
  recorder_.OnIntervention(ToS(sim_), index, x);
  PublishIntervention(index);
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

void Host::PublishIntervention(int index) {
  if (static_cast<size_t>(index) >= c_.intervention_wire.size()) return;  // a world started without observers' copy
  const std::string& wire = c_.intervention_wire[static_cast<size_t>(index)];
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
    spdlog::warn("robot {} killed by the schedule: its latches are released", r);
    r_.killed.push_back(r);
    GiveUp(r, now);
  }
  if (c_.virtual_time) vt_.hosts[static_cast<size_t>(host)].doomed = true;
}

}  // namespace flotilla::world::host
