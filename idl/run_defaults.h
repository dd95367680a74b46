// A process swarm's defaults, in one place: the scenario's resolved options
// (deploy/io/scenario_io.h SwarmOptions), the world's and the robot hosts'
// configurations start from these, so a default changes in one line.
#pragma once

namespace flotilla::run_defaults {

inline constexpr double kRealTimeFactor = 50;     // simulated seconds per wall second
inline constexpr double kDiscoveryTimeoutS = 60;  // wall: every robot found by then, or the run fails
inline constexpr double kLivelinessLeaseS = 1;    // wall: a robot silent this long is given up
inline constexpr double kLatchTimeoutS = 30;      // simulated: a contact not kept by both by then is released
inline constexpr double kPoseRateHz = 10;         // spatial worlds: pose blocks a wall second
// Wall: a link message this much later than its emulated delay is late; a
// run with more than kLateShare of its messages late says its delays are
// not honest (while it runs and in its report).
inline constexpr double kLateHopS = 0.05;
inline constexpr double kLateShare = 0.01;

}  // namespace flotilla::run_defaults
