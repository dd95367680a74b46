// What a real-time run of the plain protocol can promise about wrong
// structures.
#pragma once

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace flotilla::swarm_testing {

// Under the plain protocol a link can fire while an update is still on its
// way through a sub-assembly (a stale firing: `flotilla synth --verify
// --async` finds such traces for RGS), and build a wrong structure. In real
// time, where the bus's latency is the machine's, no seed fixes whether one
// happens; what the run promises is that none comes without a stale firing.
// (Virtual time and the locked protocol promise none at all: their tests
// say 0.) `faults` is world.json's "faults".
inline void ExpectWrongStructuresOnlyFromStaleFirings(const nlohmann::json& faults) {
  if (faults["wrong_structures"].get<int>() > 0) {
    EXPECT_GT(faults["stale_firings"].get<int>(), 0) << "a wrong structure with no stale firing: " << faults.dump();
  }
}

}  // namespace flotilla::swarm_testing
