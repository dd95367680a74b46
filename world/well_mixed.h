// The well-mixed world of the agent level: encounters form a Poisson process
// at a swarm-wide rate; each draws a uniform pair of robots and a uniform
// free connector of each (the microscopic model's pair mode, spec 6.2).
#pragma once

#include "agent/rng.h"
#include "world/environment.h"

namespace flotilla::world {

class WellMixed : public Environment {
 public:
  // `rate_hz` encounters per simulated second, the first after time `start_s`.
  WellMixed(double rate_hz, Rng rng, double start_s = 0);

  double next_time() const override { return next_; }
  bool Step(const LatchTable& latches, std::vector<Touch>& touches) override;

 private:
  double rate_;
  Rng rng_;
  double next_;
};

}  // namespace flotilla::world
