#include "monitor/bus_batch.h"

namespace flotilla::monitor {

void BusBatch::Clear() {
  statuses.clear();
  events.clear();
  poses.clear();
  worlds.clear();
  clocks.clear();
  latches.clear();
  links.clear();
  interventions.clear();
  info.reset();
  rejected = 0;
  event_unix_ns.clear();
  reset = false;
  restore.reset();
}

}  // namespace flotilla::monitor
