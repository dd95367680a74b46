#include "monitor/histogram.h"

#include <algorithm>
#include <cmath>

#include "world/yield_stats.h"

namespace flotilla::monitor {

namespace {
constexpr int kPerDecade = 4;
}  // namespace

Histogram::Histogram(double lowest, int decades, size_t keep)
    : lowest_(lowest), counts_(static_cast<size_t>(decades * kPerDecade + 2), 0), keep_(keep) {}

double Histogram::edge(int i) const { return lowest_ * std::pow(10.0, static_cast<double>(i) / kPerDecade); }

void Histogram::Add(double v) {
  if (!std::isfinite(v)) return;
  v = std::max(v, 0.0);
  int bin = 0;
  if (v >= lowest_) {
    bin = 1 + static_cast<int>(std::floor(std::log10(v / lowest_) * kPerDecade));
    bin = std::clamp(bin, 1, bins() - 1);
  }
  ++counts_[bin];
  ++total_;
  max_ = std::max(max_, v);
  if (kept_.size() < keep_) {
    kept_.push_back(v);
    return;
  }
  // splitmix64: a uniform slot among all values seen.
  state_ += 0x9E3779B97F4A7C15ull;
  uint64_t z = state_;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  if (const uint64_t j = z % total_; j < keep_) kept_[j] = v;
}

double Histogram::Quantile(double q) const {
  if (kept_.empty()) return 0;
  std::vector<double> v = kept_;
  return world::Quantile(v, q);
}

void Histogram::Save(pb::TrackerState::Histogram* out, size_t sample) const {
  for (uint64_t c : counts_) out->add_counts(c);
  out->set_total(total_);
  out->set_max(max_);
  const size_t step = std::max<size_t>(1, kept_.size() / std::max<size_t>(1, sample));
  for (size_t i = 0; i < kept_.size(); i += step) out->add_sample(kept_[i]);
}

void Histogram::Restore(const pb::TrackerState::Histogram& in) {
  for (size_t i = 0; i < counts_.size(); ++i) counts_[i] = i < static_cast<size_t>(in.counts_size()) ? in.counts(static_cast<int>(i)) : 0;
  total_ = in.total();
  max_ = std::isfinite(in.max()) ? in.max() : 0;
  kept_.clear();
  for (double v : in.sample()) {
    if (std::isfinite(v) && kept_.size() < keep_) kept_.push_back(v);
  }
}

}  // namespace flotilla::monitor
