#include "world/yield_stats.h"

#include <algorithm>
#include <cmath>

namespace flotilla::world {

double Quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * q;
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

Distribution Describe(std::vector<double> values) {
  Distribution d;
  d.count = static_cast<int>(values.size());
  if (values.empty()) return d;
  double sum = 0;
  for (double v : values) sum += v;
  d.mean = sum / static_cast<double>(values.size());
  double ss = 0;
  for (double v : values) ss += (v - d.mean) * (v - d.mean);
  d.sd = values.size() > 1 ? std::sqrt(ss / static_cast<double>(values.size() - 1)) : 0;
  d.q10 = Quantile(values, 0.1);
  d.q50 = Quantile(values, 0.5);
  d.q90 = Quantile(values, 0.9);
  return d;
}

EnsembleSummary Summarize(const Ensemble& e, const MicroOptions& micro, int target_size) {
  EnsembleSummary s;
  s.runs = static_cast<int>(e.runs.size());
  s.max_yield = micro.modules / target_size;
  size_t samples = 0;
  for (const RunResult& r : e.runs) samples = std::max(samples, r.yield.size());
  const uint64_t every = micro.sample_every == 0 ? micro.steps : micro.sample_every;
  for (size_t i = 0; i < samples; ++i) {
    std::vector<double> v;
    for (const RunResult& r : e.runs) {
      if (i < r.yield.size()) v.push_back(r.yield[i]);
    }
    s.curve.push_back({i * every, Describe(std::move(v))});
  }
  std::vector<double> first, max, links, unlinks;
  int reached = 0;
  for (const RunResult& r : e.runs) {
    if (r.first_target_step >= 0) first.push_back(static_cast<double>(r.first_target_step));
    if (r.max_yield_step >= 0) {
      max.push_back(static_cast<double>(r.max_yield_step));
      ++reached;
    }
    links.push_back(static_cast<double>(r.counters.links));
    unlinks.push_back(static_cast<double>(r.counters.unlinks));
    s.wrong_structures += r.counters.wrong_structures;
    s.targets_broken += r.counters.targets_broken;
  }
  s.first_target_step = Describe(std::move(first));
  s.max_yield_step = Describe(std::move(max));
  s.reached_max_fraction = s.runs ? static_cast<double>(reached) / s.runs : 0;
  s.formation_events = Describe(std::move(links));
  s.unlink_events = Describe(std::move(unlinks));
  return s;
}

}  // namespace flotilla::world
