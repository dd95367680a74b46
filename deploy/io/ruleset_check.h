// A ruleset read from a file (a hand-edited one may not build anything) is
// looked at before a simulation or a swarm runs it: a small swarm's
// exhaustive verification (one target's worth of modules, a bounded number
// of states) that finds the target out of reach, or wrong structures
// stable, is said with an example. (What makes a file unreadable, such as
// two rules with one left side or a label no rule produces, is refused by
// deploy/io/ruleset_io.h with its line.)
#pragma once

#include <string>
#include <vector>

#include "synth/ruleset.h"
#include "synth/target.h"

namespace flotilla::deploy {

// `where` names the file in the warnings.
std::vector<std::string> RulesetWarnings(const synth::Ruleset& rs, const synth::Target& t, const std::string& where);

}  // namespace flotilla::deploy
