// Whether an update rule is due somewhere in a sub-assembly: some bond of
// it joins two labels that an update rule rewrites. A link rule fired on a
// sub-assembly with an update due fired on a stale label (the instant model
// would have applied the update first); a cascade of updates has ended when
// none is due. Shared by the world's run recorder and the monitor's tracker.
#pragma once

#include <functional>

#include "synth/label.h"
#include "synth/ruleset.h"
#include "world/assemblies.h"

namespace flotilla::world {

// `label_of(v)` gives the label module v holds.
bool UpdateDue(const synth::Ruleset& rules, const Assemblies& as, int m,
               const std::function<synth::Label(int)>& label_of);

}  // namespace flotilla::world
