// What one call of a microscopic sampler advanced: `steps` encounters, the
// last of which changed the swarm if `changed` (the ones before it did not).
#pragma once

#include <cstdint>

namespace flotilla::world {

struct MicroAdvance {
  uint64_t steps = 0;
  bool changed = false;
};

}  // namespace flotilla::world
