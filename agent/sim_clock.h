// A robot's view of the world's simulated time. On the world's host the
// clock is exact: simulated time is a linear function of CLOCK_MONOTONIC,
// which every process of one boot shares, so all robots there agree on it
// (the history's order relies on that). Elsewhere the last sample is
// extrapolated at the real-time factor. Never runs backward. Pure (wall
// time is passed in), so it is tested without a bus.
#pragma once

#include <algorithm>
#include <cstdint>

namespace flotilla::agent {

class SimClock {
 public:
  // A clock sample: simulated time `sim_ns` read at local wall time `wall_ns`.
  void Update(int64_t sim_ns, double rtf, int64_t wall_ns) {
    if (exact_) return;
    anchor_sim_ = sim_ns;
    anchor_wall_ = wall_ns;
    rtf_ = rtf;
    valid_ = true;
  }
  // The world's own definition, valid on its host: sim = (wall - epoch) * rtf.
  void SetExact(int64_t epoch_wall_ns, double rtf) {
    anchor_sim_ = 0;
    anchor_wall_ = epoch_wall_ns;
    rtf_ = rtf;
    valid_ = exact_ = true;
  }
  bool valid() const { return valid_; }
  bool exact() const { return exact_; }
  double rtf() const { return rtf_; }

  // Simulated time at local wall time `wall_ns`.
  int64_t Now(int64_t wall_ns) {
    if (!valid_) return last_;
    const int64_t t = anchor_sim_ + static_cast<int64_t>(static_cast<double>(wall_ns - anchor_wall_) * rtf_);
    last_ = std::max(last_, t);
    return last_;
  }
  // Wall nanoseconds from `wall_ns` until simulated time `sim_ns` (0 if past).
  int64_t WallUntil(int64_t sim_ns, int64_t wall_ns) {
    const int64_t now = Now(wall_ns);
    if (sim_ns <= now || rtf_ <= 0) return 0;
    return static_cast<int64_t>(static_cast<double>(sim_ns - now) / rtf_) + 1;
  }

 private:
  int64_t anchor_sim_ = 0, anchor_wall_ = 0, last_ = 0;
  double rtf_ = 1;
  bool valid_ = false, exact_ = false;
};

}  // namespace flotilla::agent
