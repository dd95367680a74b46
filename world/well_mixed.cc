#include "world/well_mixed.h"

#include <cmath>

namespace flotilla::world {

WellMixed::WellMixed(double rate_hz, Rng rng, double start_s) : rate_(rate_hz), rng_(rng), next_(start_s) {
  next_ -= std::log(1.0 - rng_.Uniform()) / rate_;
}

bool WellMixed::Step(const LatchTable& latches, std::vector<Touch>& touches) {
  next_ -= std::log(1.0 - rng_.Uniform()) / rate_;
  const Assemblies& as = latches.assemblies();
  const int n = as.modules();
  const int x = static_cast<int>(rng_.Below(n));
  int y = static_cast<int>(rng_.Below(n - 1));
  if (y >= x) ++y;
  if (as.component(x) == as.component(y) || latches.reserved(x) || latches.reserved(y)) return true;
  if (as.free_slots(x) == 0 || as.free_slots(y) == 0) return true;
  const int cx = as.FreeSlot(x, static_cast<int>(rng_.Below(as.free_slots(x))));
  const int cy = as.FreeSlot(y, static_cast<int>(rng_.Below(as.free_slots(y))));
  if (latches.CanOpen(x, cx, y, cy)) touches.push_back({x, cx, y, cy});
  return true;
}

}  // namespace flotilla::world
