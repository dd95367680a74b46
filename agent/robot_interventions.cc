// The schedule's kill, in an agent process: at its simulated time the
// process dies as a killed process does, without a word on the bus (the
// world gives its robots up at the same time; docs/interventions.md).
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
  spdlog::warn("killed by the run's schedule at {:.3f} s (simulated): this process dies now", ToS(now));
  spdlog::default_logger()->flush();
  raise(SIGKILL);
  std::_Exit(128 + SIGKILL);  // not reached
}

}  // namespace flotilla::agent::host
