// The tank of a scenario (idl/flotilla.proto Tank) to world::TankSetup and
// back: defaults filled in, every value checked, the flow made (synthetic)
// or loaded (CSV, relative to the scenario).
#pragma once

#include <string>

#include "deploy/io/textproto.h"
#include "flotilla.pb.h"
#include "world/agent_world.h"

namespace flotilla::deploy {

struct TankConfig {
  world::TankSetup setup;        // model and flow
  double duration_s = 3600;      // per run
  double sample_every_s = 10;
  pb::Tank resolved;             // every field set; flow_file absolute
};

// `where` locates the message's fields in errors; `scenario_path` resolves
// a relative flow_file.
StatusOr<TankConfig> TankFromProto(const pb::Tank& t, const SourceMap& where, const std::string& scenario_path);

}  // namespace flotilla::deploy
