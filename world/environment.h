// Where robots meet. An environment proposes contacts between connectors of
// robots in different sub-assemblies; the world opens those its latch table
// allows and tells both robots. The well-mixed model (world/well_mixed.h)
// and the Bullet tank implement it; the in-process agent level and
// flotilla-world drive it in simulated time.
#pragma once

#include <cstdint>
#include <vector>

#include "world/connectors.h"
#include "world/latch_table.h"

namespace flotilla::world {

// Two connectors that touched: robot a's slot sa against robot b's slot sb.
struct Touch {
  int a = -1, sa = 0, b = -1, sb = 0;
};

class Environment {
 public:
  virtual ~Environment() = default;
  // Simulated time of the environment's next event (an encounter, a physics step).
  virtual double next_time() const = 0;
  // Runs the event due at next_time() and appends the contacts it proposes,
  // each one that `latches.CanOpen` at the time (opening one may rule out a
  // later one: the caller checks again). Returns whether the event counts as an
  // encounter (a step of the microscopic model's clock).
  virtual bool Step(const LatchTable& latches, std::vector<Touch>& touches) = 0;
  // The world opened a latch between two touching connectors (the bodies
  // join), made it a bond, or released it, bond or not (they part).
  virtual void OnOpened(const LatchTable::Latch&) {}
  virtual void OnBonded(const LatchTable::Latch&) {}
  virtual void OnReleased(const LatchTable::Latch&) {}
  // Spatial environments: where each robot's body is (false: no bodies).
  virtual bool Poses(std::vector<Pose>&) const { return false; }
};

}  // namespace flotilla::world
