// What a sample from the bus may hold in one run: robot ids of the swarm,
// connectors of its modules, labels its ruleset can produce (l_a values that
// appear in some rule, or 0), hops up to N, rule indexes. Everything a
// process takes from the bus passes these before it is used, whoever sent
// it (the bus is input too).
#pragma once

#include <cstdint>
#include <vector>

#include "synth/ruleset.h"

namespace flotilla::agent {

class SampleLimits {
 public:
  SampleLimits(const synth::Ruleset& rules, int modules);

  bool Robot(uint32_t r) const { return r < modules_; }
  bool Connector(uint32_t slot) const { return slot >= 1 && slot <= connectors_; }
  // A connector, or 0 for none (l_n, a relative hop).
  bool ConnectorOrNone(uint32_t slot) const { return slot <= connectors_; }
  bool LabelA(uint32_t a) const;
  bool Rule(uint32_t i) const { return i < rules_; }
  uint32_t connectors() const { return connectors_; }

 private:
  uint32_t modules_, connectors_, rules_;
  std::vector<uint32_t> labels_;  // sorted
};

// A sliding window over sequence numbers (the anti-replay window of IPsec,
// RFC 4303 3.4.3, 256 wide): a number already seen, or older than the newest
// by the width or more, is refused; numbers may arrive out of order within
// the window (the link reorders, and a message may take the world's relay
// or the direct way). Sequence numbers start at 1.
class SeqWindow {
 public:
  static constexpr uint64_t kWidth = 256;
  bool Accept(uint64_t seq);

 private:
  bool Test(uint64_t seq) const { return bits_[(seq % kWidth) / 64] >> (seq % 64) & 1; }
  void Set(uint64_t seq, bool on);
  uint64_t newest_ = 0;
  uint64_t bits_[kWidth / 64] = {};  // bit seq % kWidth: seq was seen (for the kWidth newest)
};

}  // namespace flotilla::agent
