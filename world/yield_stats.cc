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

KsResult KolmogorovSmirnov(std::vector<double> a, std::vector<double> b) {
  KsResult r;
  if (a.empty() || b.empty()) return r;
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  size_t i = 0, j = 0;
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  while (i < a.size() && j < b.size()) {
    const double x = std::min(a[i], b[j]);
    while (i < a.size() && a[i] <= x) ++i;
    while (j < b.size() && b[j] <= x) ++j;
    r.d = std::max(r.d, std::abs(static_cast<double>(i) / na - static_cast<double>(j) / nb));
  }
  const double en = std::sqrt(na * nb / (na + nb));
  const double lambda = (en + 0.12 + 0.11 / en) * r.d;
  double sum = 0, sign = 1, previous = 0;
  r.p_value = 1;
  for (int k = 1; k <= 100; ++k) {
    const double term = sign * 2 * std::exp(-2 * k * k * lambda * lambda);
    sum += term;
    if (std::abs(term) <= 1e-3 * previous || std::abs(term) <= 1e-8 * sum) {
      r.p_value = std::clamp(sum, 0.0, 1.0);
      return r;
    }
    sign = -sign;
    previous = std::abs(term);
  }
  r.p_value = 1;  // no convergence: lambda is tiny, the samples agree
  return r;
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
