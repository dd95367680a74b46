// Exhaustive verification of a ruleset on a small swarm: every configuration
// reachable from isolated modules, up to rotation, translation and the
// identity of modules, under the microscopic model's actions (link with
// geometry, unlink, instant update closure). Asynchronous (`async`): an
// update is a message in flight along a bond, and its delivery a transition
// of its own, interleaved with links and unlinks anywhere in the swarm, as
// when updates take time to propagate.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "synth/ruleset.h"
#include "synth/status.h"
#include "synth/target.h"

namespace flotilla::synth {

struct VerifyOptions {
  int modules = 0;                  // swarm size M (>= 1)
  size_t max_states = 1'000'000;    // stop exploring beyond this many states
  bool async = false;               // updates delivered one at a time, interleaved
  // With async: the locked protocol's guarantee (agent/PROTOCOL.md): a link
  // or an unlink only between components with no update in flight.
  bool locked = false;
  // Called now and then on long explorations: states found, states explored.
  std::function<void(size_t, size_t)> progress = nullptr;
};

struct VerifyReport {
  int modules = 0;
  int max_yield = 0;                // floor(M / |V|)
  size_t states = 0;                // distinct reachable configurations
  size_t transitions = 0;
  bool complete = true;             // false if max_states was reached
  // States from which the maximum yield can no longer be reached.
  size_t deadlocked_states = 0;
  // One such state: its components with multiplicities, each module as
  // (cell)=l_a/l_n, e.g. "9 x [1 module: (0,0)=0/0]; 1 x [3 modules: ...]".
  std::string example_deadlock;
  // Components, other than the target, that no rule can change, as found in
  // reachable states (labelled, with their cells).
  std::vector<std::string> stable_wrong;
  // A finished target is never changed by any rule: no unlink or update
  // applies to it and no link rule matches one of its free connectors (in
  // the asynchronous model, once its updates have all been delivered).
  bool target_absorbing = true;
  // Asynchronous: components of a shape the instant model never forms.
  bool async = false;
  bool locked = false;  // links and unlinks only between quiescent components
  std::vector<std::string> wrong_shapes;
  // Asynchronous: the shortest sequence of transitions from isolated modules
  // to the first wrong structure found (a wrong shape or a stable
  // non-target), one line each.
  std::vector<std::string> trace;
  bool ok() const {
    return complete && deadlocked_states == 0 && stable_wrong.empty() && target_absorbing && wrong_shapes.empty();
  }
};

// Explores the configurations of `options.modules` modules running `rs` for
// target `t`. Fails on an abstract ruleset (no geometry), on a ruleset whose
// N differs from the target's, or when two update rules match one bond.
StatusOr<VerifyReport> Verify(const Ruleset& rs, const Target& t, const VerifyOptions& options);

}  // namespace flotilla::synth
