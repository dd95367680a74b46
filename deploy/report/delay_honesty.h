// Whether a process swarm's emulated link delays are what was asked for.
// In real time, a message's delivery is late by the bus's own wall-clock
// latency, and simulated time multiplies it by the real-time factor: at
// 400x, 2 ms of bus is 0.8 simulated seconds. A run warns, before it starts
// (from the bus's typical latency) and at its end (from what it measured),
// when that error exceeds a tenth of the smallest delay it studies, and
// says which factor would keep it below.
#pragma once

#include <optional>
#include <string>

#include "agent/link_model.h"
#include "idl/run_defaults.h"

namespace flotilla::deploy {

// The bus's own latency beside a swarm of 24 processes on 2 cores, p99 of
// a link message's hop beyond its emulated delay (swarm_bench, docs/figures.md:
// 1.9 ms); the estimate before a run has measured its own.
inline constexpr double kTypicalBusHopP99WallS = 2e-3;
// The error allowed, as a part of the smallest delay.
inline constexpr double kDelayErrorShare = 0.1;

// The smallest delay the link emulates (0: none): a constant's value, a
// uniform's low end (its high end if that is 0), a normal's mean minus two
// deviations (its mean if that is not positive), an exponential's mean (it
// has no least value), the least positive sample.
double SmallestDelay(const agent::DelaySpec& d);

// The largest factor that keeps an error of `wall_error_s` (wall) within
// the allowed share of `smallest_s`.
double HonestFactor(double smallest_s, double wall_error_s);

// A warning, or none: at `factor`, a delay error of `sim_error_p99_s`
// (simulated) against delays whose smallest is `smallest_s`; `measured`
// says whether the error was measured or estimated.
std::optional<std::string> DelayWarning(double factor, double smallest_s, double sim_error_p99_s, bool measured);

// Whatever the factor, a machine that falls behind (too many processes for
// its cores) delivers messages late in wall time: "delays not honest: 3 % of
// hops more than 50 ms late", for a share of hops later than `bound_s`
// (wall) beyond their delay. Honest while the share is at most
// run_defaults::kLateShare.
std::string LateHopsText(double share, double bound_s);

}  // namespace flotilla::deploy
