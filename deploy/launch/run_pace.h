// The pace of a run as its progress lines say it: simulated seconds and
// encounters per wall second over the last few seconds, and when the run
// should end where a time limit, a wall limit or a target yield says so
// (the last from the yield's pace so far: an estimate, and said to be one).
#pragma once

#include <cstdint>
#include <deque>
#include <string>

namespace flotilla::deploy::launch {

struct PaceLimits {
  double time_limit_s = 0;   // simulated; 0: none
  double wall_limit_s = 0;   // wall, from the watch's start; 0: none
};

class RunPace {
 public:
  explicit RunPace(PaceLimits limits) : limits_(limits) {}

  // A world status seen `wall_s` after the watch began: its time,
  // encounters, yield and the yield it stops at (0: none).
  void Note(double wall_s, double sim_s, uint64_t encounters, uint32_t yield, uint32_t target);

  // "  12 s/s  105 encounters/s  ends in about 35 s (time limit)", or what
  // of it is known so far ("" before two statuses a second apart).
  std::string Text() const;

  // A pause: the pace after it is measured afresh.
  void Forget() { seen_.clear(); }

 private:
  struct Seen {
    double wall_s, sim_s;
    uint64_t encounters;
  };
  static constexpr double kWindowS = 10;  // the pace of the last seconds, not the whole run's
  PaceLimits limits_;
  std::deque<Seen> seen_;
  uint32_t yield_ = 0, target_ = 0;
};

// A wall duration as a person reads it: "35 s", "4 min", "2.5 h".
std::string HumanDuration(double s);

}  // namespace flotilla::deploy::launch
