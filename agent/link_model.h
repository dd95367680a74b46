// The emulated inductive link between two latched connectors: per-hop delay
// drawn from a distribution, loss, duplication, reordering, and a message
// rate beyond which messages queue. Pure model: it computes arrival times;
// the host (discrete-event simulation or DDS adapter) delivers them, and drops
// whatever is in flight when the latch is released.
#pragma once

#include <string>
#include <vector>

#include "agent/rng.h"
#include "synth/status.h"

namespace flotilla::agent {

// A delay distribution, in seconds. Negative draws are clamped to 0.
struct DelaySpec {
  enum class Kind { kConstant, kUniform, kNormal, kExponential, kSamples };
  Kind kind = Kind::kConstant;
  double a = 0;                 // constant: value; uniform: low; normal: mean; exponential: mean
  double b = 0;                 // uniform: high; normal: standard deviation
  std::vector<double> samples;  // kSamples: drawn uniformly

  double Draw(Rng& rng) const;
  double Mean() const;
};

// "const:0.1", "uniform:0.05,0.2", "normal:0.1,0.02", "exp:0.1", or
// "samples:FILE" (one delay in seconds a line; '#' starts a comment). A bare
// number means const.
StatusOr<DelaySpec> ParseDelay(const std::string& text);

// Whether a delay is one a link can draw from: finite, no negative delay,
// high not below low, a standard deviation not negative, samples given.
// Says what is wrong otherwise (ParseDelay and a run plan's reader use it).
Status CheckDelay(const DelaySpec& d);

struct LinkOptions {
  DelaySpec delay;          // per hop
  double loss = 0;          // probability a message is lost
  double duplication = 0;   // probability it arrives twice (independent delays)
  double reordering = 0;    // probability it is held back by one more delay draw
  double rate_hz = 0;       // messages per second per connector and direction; 0: no limit
};

// One direction of one latched connector pair: its rate limit's queue.
class LinkDirection {
 public:
  // The arrival times (none, one or two) of a message sent at `now` over a
  // link of options `o` (the link in force then: agent/intervention.h).
  std::vector<double> Send(double now, const LinkOptions& o, Rng& rng);

 private:
  double next_free_ = 0;  // the rate limit's queue
};

}  // namespace flotilla::agent
