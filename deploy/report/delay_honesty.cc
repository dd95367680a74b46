#include "deploy/report/delay_honesty.h"

#include <algorithm>
#include <cstdio>

namespace flotilla::deploy {

double SmallestDelay(const agent::DelaySpec& d) {
  using K = agent::DelaySpec::Kind;
  switch (d.kind) {
    case K::kConstant: return std::max(0.0, d.a);
    case K::kUniform: return d.a > 0 ? d.a : std::max(0.0, d.b);
    case K::kNormal: return d.a - 2 * d.b > 0 ? d.a - 2 * d.b : std::max(0.0, d.a);
    case K::kExponential: return std::max(0.0, d.a);
    case K::kSamples: {
      double least = 0;
      for (double s : d.samples) {
        if (s > 0 && (least == 0 || s < least)) least = s;
      }
      return least;
    }
  }
  return 0;
}

double HonestFactor(double smallest_s, double wall_error_s) {
  return wall_error_s > 0 ? kDelayErrorShare * smallest_s / wall_error_s : 0;
}

std::optional<std::string> DelayWarning(double factor, double smallest_s, double sim_error_p99_s, bool measured) {
  if (!(smallest_s > 0) || !(factor > 0) || sim_error_p99_s <= kDelayErrorShare * smallest_s) return std::nullopt;
  const double wall_error = sim_error_p99_s / factor;
  const double honest = HonestFactor(smallest_s, wall_error);
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "at %gx the emulated link delay is off by %s %.3g s of simulated time (p99: %.3g ms of the bus's own "
                "wall-clock latency, times the factor), more than a tenth of the smallest delay, %.3g s: the delays "
                "are not what was asked; choose --rtf %.3g or less",
                factor, measured ? "a measured" : "an expected", sim_error_p99_s, wall_error * 1e3, smallest_s,
                std::max(honest, 0.001));
  return std::string(buf);
}

std::string LateHopsText(double share, double bound_s) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "delays not honest: %.3g %% of hops more than %.3g ms late", 100 * share,
                bound_s * 1e3);
  return std::string(buf);
}

}  // namespace flotilla::deploy
