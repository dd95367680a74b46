#include "agent/sample_limits.h"

#include <algorithm>

namespace flotilla::agent {

SampleLimits::SampleLimits(const synth::Ruleset& rules, int modules)
    : modules_(static_cast<uint32_t>(std::max(modules, 0))),
      connectors_(static_cast<uint32_t>(std::max(rules.connectors(), 0))),
      rules_(static_cast<uint32_t>(rules.rules().size())) {
  labels_.push_back(0);
  for (const synth::Rule& r : rules.rules()) {
    for (int k = 0; k < 2; ++k) {
      labels_.push_back(r.lhs[k].a);
      labels_.push_back(r.rhs[k].a);
    }
  }
  std::sort(labels_.begin(), labels_.end());
  labels_.erase(std::unique(labels_.begin(), labels_.end()), labels_.end());
}

bool SampleLimits::LabelA(uint32_t a) const { return std::binary_search(labels_.begin(), labels_.end(), a); }

void SeqWindow::Set(uint64_t seq, bool on) {
  const uint64_t bit = uint64_t{1} << (seq % 64);
  uint64_t& word = bits_[(seq % kWidth) / 64];
  word = on ? word | bit : word & ~bit;
}

bool SeqWindow::Accept(uint64_t seq) {
  if (seq == 0) return false;
  if (seq > newest_) {
    if (seq - newest_ >= kWidth) {
      for (uint64_t& w : bits_) w = 0;
    } else {
      for (uint64_t s = newest_ + 1; s < seq; ++s) Set(s, false);
    }
    Set(seq, true);
    newest_ = seq;
    return true;
  }
  if (newest_ - seq >= kWidth || Test(seq)) return false;
  Set(seq, true);
  return true;
}

}  // namespace flotilla::agent
