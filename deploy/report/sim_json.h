// The JSON of `flotilla sim --format json` ("flotilla.sim.v1", docs/formats.md "JSON
// output"), in pieces shared by the command and the Python module, so that
// both say the same of the same runs.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "deploy/io/scenario_io.h"
#include "deploy/report/sim_ensemble.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {

nlohmann::json DistributionJson(const world::Distribution& d);

// The document's head: what was simulated (its "rulesets" empty).
nlohmann::json SimDocumentJson(const SimSetup& s, bool interrupted);

// One ruleset's ensemble, as an entry of "rulesets" (the agent level adds
// its own fields to it).
nlohmann::json EnsembleJson(const std::string& name, const world::EnsembleSummary& summary, double seconds);

// The same entry with the agent level's fields when it ran at that level.
nlohmann::json SimEnsembleJson(const SimEnsemble& e);

}  // namespace flotilla::deploy
