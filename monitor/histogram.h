// A histogram of positive durations on logarithmic bins (four a decade, from
// `lowest` up), with a bin for zero and one for everything above the top,
// plus exact quantiles over the values kept (the first `keep`, then a
// uniform reservoir: memory stays bounded on long runs). A value type.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "flotilla.pb.h"

namespace flotilla::monitor {

class Histogram {
 public:
  // Bins cover [lowest, lowest * 10^decades); below lowest counts as zero.
  Histogram(double lowest, int decades, size_t keep = 20000);

  void Add(double v);

  int bins() const { return static_cast<int>(counts_.size()); }
  // Bin 0: zero (below lowest); bin i in 1..bins-2: [edge(i-1), edge(i));
  // the last: edge(bins-2) and above.
  double edge(int i) const;
  uint64_t count(int bin) const { return counts_[bin]; }
  uint64_t total() const { return total_; }
  double max() const { return max_; }
  // The q-quantile of the values kept (type 7); 0 if none.
  double Quantile(double q) const;

  // What a snapshot keeps (counts, total, max and up to `sample` of the
  // values kept), and back.
  void Save(pb::TrackerState::Histogram* out, size_t sample = 256) const;
  void Restore(const pb::TrackerState::Histogram& in);

 private:
  double lowest_;
  std::vector<uint64_t> counts_;
  std::vector<double> kept_;
  size_t keep_;
  uint64_t total_ = 0;
  uint64_t state_ = 0x9E3779B97F4A7C15ull;  // reservoir draws (deterministic)
  double max_ = 0;
};

}  // namespace flotilla::monitor
