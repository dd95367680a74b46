#include "world/world_report.h"

namespace flotilla::world {

const char* WorldEndName(WorldEnd e) {
  switch (e) {
    case WorldEnd::kTargetYield: return "target_yield";
    case WorldEnd::kTimeLimit: return "time_limit";
    case WorldEnd::kStopped: return "stopped";
    case WorldEnd::kNotDiscovered: return "not_discovered";
    case WorldEnd::kFailed: return "failed";
    case WorldEnd::kConflict: return "conflict";
  }
  return "failed";
}

}  // namespace flotilla::world
