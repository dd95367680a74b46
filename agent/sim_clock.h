// The world's simulated time. It is piecewise linear in wall time: a
// `ClockSegment` holds from the last change (the start, a pause, a resume, a
// new real-time factor) on, and runs at rate 0 while the run is paused, so
// that timers and link delays pause with it. `SimClock` is a robot's view of
// it: exact on the world's host (the segment is a linear function of
// CLOCK_MONOTONIC, which every process of one boot shares, so all robots
// there agree on time; the history's order relies on that), extrapolated
// from the last sample elsewhere; it never runs backward. Pure (wall time
// is passed in), so it is tested without a bus.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>

namespace flotilla::agent {

// sim = anchor_sim + (wall - anchor_wall) * rate.
struct ClockSegment {
  int64_t anchor_wall_ns = 0;
  int64_t anchor_sim_ns = 0;
  double rate = 0;  // simulated seconds per wall second; 0 while paused

  int64_t At(int64_t wall_ns) const {
    return anchor_sim_ns + static_cast<int64_t>(static_cast<double>(wall_ns - anchor_wall_ns) * rate);
  }
  // The segment that continues this one at `wall_ns` with another rate.
  ClockSegment Then(int64_t wall_ns, double new_rate) const { return {wall_ns, At(wall_ns), new_rate}; }
};

class SimClock {
 public:
  static constexpr int64_t kForever = std::numeric_limits<int64_t>::max();

  // A clock sample from another host: simulated time `sim_ns` read at local
  // wall time `wall_ns`, advancing at `rate`. Ignored once the clock is exact.
  void Update(int64_t sim_ns, double rate, int64_t wall_ns) {
    if (exact_) return;
    Set({wall_ns, sim_ns, rate});
  }
  // The world's own segment, valid on its host.
  void SetExact(const ClockSegment& s) {
    Set(s);
    exact_ = true;
  }
  bool valid() const { return valid_; }
  bool exact() const { return exact_; }
  double rate() const { return seg_.rate; }
  bool paused() const { return valid_ && seg_.rate <= 0; }
  // Counts changes of segment (each pause, resume or new factor): a wall
  // interval within one segment maps to simulated time by one rate.
  uint64_t segment() const { return changes_; }

  // Simulated time at local wall time `wall_ns`.
  int64_t Now(int64_t wall_ns) {
    if (!valid_) return last_;
    last_ = std::max(last_, seg_.At(wall_ns));
    return last_;
  }
  // Wall nanoseconds from `wall_ns` until simulated time `sim_ns`: 0 if it
  // has come, kForever while the clock stands still.
  int64_t WallUntil(int64_t sim_ns, int64_t wall_ns) {
    const int64_t now = Now(wall_ns);
    if (sim_ns <= now) return 0;
    if (seg_.rate <= 0) return kForever;
    return static_cast<int64_t>(static_cast<double>(sim_ns - now) / seg_.rate) + 1;
  }

 private:
  void Set(const ClockSegment& s) {
    if (valid_ && s.rate != seg_.rate) ++changes_;
    seg_ = s;
    valid_ = true;
  }

  ClockSegment seg_;
  int64_t last_ = 0;
  uint64_t changes_ = 0;
  bool valid_ = false, exact_ = false;
};

}  // namespace flotilla::agent
