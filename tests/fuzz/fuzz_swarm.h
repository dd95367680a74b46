// The swarm the bus-sample fuzz targets run in: the chain of six under RGS
// (S_max 2), eight robots, two to a process.
#pragma once

#include "deploy/io/target_io.h"
#include "synth/synthesis.h"
#include "tests/fuzz/fuzz_files.h"

namespace flotilla::fuzz {

struct FuzzSwarm {
  static constexpr int kModules = 8;
  static constexpr int kRobotsPerHost = 2;
  synth::Target target;
  synth::Ruleset rules;
};

inline const FuzzSwarm& TheSwarm() {
  static const FuzzSwarm swarm = [] {
    auto t = deploy::LoadTarget(SourcePath("deploy/targets/chain6.textproto"));
    FUZZ_ASSERT(t.ok());
    synth::SynthOptions o;
    auto s = synth::Synthesize(*t, o);
    FUZZ_ASSERT(s.ok());
    return FuzzSwarm{*t, s->ruleset};
  }();
  return swarm;
}

}  // namespace flotilla::fuzz
