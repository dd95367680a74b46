// Rulesets as files (idl/flotilla.proto Ruleset): written by `flotilla synth
// -o`, read by the simulators and the verifier, checked on the way in.
#pragma once

#include <string>

#include "deploy/io/textproto.h"
#include "flotilla.pb.h"
#include "synth/ruleset.h"
#include "synth/synthesis.h"
#include "synth/target.h"

namespace flotilla::deploy {

// A ruleset with the target it builds.
struct RulesetFile {
  std::string name;
  std::string algorithm;
  int smax = 0;
  synth::Ruleset ruleset;
  synth::Target target;
};

// `canonical` sorts each rule's transitions as the paper prints them; a
// history keeps the rules exactly as run, since it refers to their sides.
pb::Ruleset RulesetToProto(const synth::Synthesis& s, const synth::Target& t, bool canonical = true);

// Checks and converts: every rule has a kind; hops lie in 0..N (0 only with
// label 0 unless abstract); N matches the target's; every label a rule reads
// is produced by some rule (or is 0, the isolated module).
StatusOr<RulesetFile> RulesetFromProto(const pb::Ruleset& msg, const SourceMap& where);

StatusOr<RulesetFile> LoadRuleset(const std::string& path);

}  // namespace flotilla::deploy
