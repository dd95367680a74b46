// Statistics of an ensemble: the yield curve's mean, spread and quantiles at
// each sample step, and when runs first made a target and reached the
// maximum yield.
#pragma once

#include <cstdint>
#include <vector>

#include "world/ensemble.h"

namespace flotilla::world {

// Quantile q in [0, 1] by linear interpolation between order statistics
// (Hyndman-Fan type 7, as R and numpy by default). `v` is sorted in place.
double Quantile(std::vector<double>& v, double q);

struct Distribution {
  int count = 0;  // values it was computed from
  double mean = 0, sd = 0, q10 = 0, q50 = 0, q90 = 0;
};
Distribution Describe(std::vector<double> values);

struct YieldPoint {
  uint64_t step = 0;
  Distribution yield;
};

struct EnsembleSummary {
  int runs = 0;
  int max_yield = 0;
  std::vector<YieldPoint> curve;
  Distribution first_target_step;  // over runs that made a target
  Distribution max_yield_step;     // over runs that reached the maximum yield
  double reached_max_fraction = 0;
  Distribution formation_events;   // links per run
  Distribution unlink_events;
  uint64_t wrong_structures = 0;   // summed over runs (a correct ruleset: 0)
  uint64_t targets_broken = 0;
};

// Two-sample Kolmogorov-Smirnov test: the largest distance between the two
// empirical distribution functions, and its asymptotic p-value (Numerical
// Recipes' probks; with ties, as for counts, it is conservative).
struct KsResult {
  double d = 0;
  double p_value = 1;
};
KsResult KolmogorovSmirnov(std::vector<double> a, std::vector<double> b);

EnsembleSummary Summarize(const Ensemble& e, const MicroOptions& micro, int target_size);

}  // namespace flotilla::world
