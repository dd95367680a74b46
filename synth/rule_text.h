// Reading rules written in the paper's notation (the inverse of ToString):
// link "(0,0) (0,0) -> (1,1)-(2,1)", update "(1,1)-(3,3) -> (6,1)-(5,1)",
// unlink "(1,1)-(2,1) -> (0,0) (0,0)"; abstract labels are bare numbers.
#pragma once

#include <string_view>

#include "synth/rule.h"
#include "synth/status.h"

namespace flotilla::synth {

// `reverse` marks an update as a reverse update (the notation cannot tell).
StatusOr<Rule> ParsePaperRule(std::string_view text, int connectors, bool reverse = false);

}  // namespace flotilla::synth
