// A pose block as Foxglove's SceneUpdate: each robot a cube (the module's
// side, part of it deep) at its pose, turned by yaw, coloured by
// sub-assembly (the dashboard's palette: 24 hues; free modules and lost
// robots grey), replacing the last of its id ("robot-N", frame "tank").
// For recordings and for Foxglove live.
#pragma once

#include "flotilla.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "monitor/tracker.h"

namespace flotilla::monitor {

// `tracker` (may be null) gives the colours; `side_m` 0: the Lily's 3.5 cm.
foxglove::SceneUpdate SceneUpdateOf(const pb::PoseBlock& p, double side_m, const Tracker* tracker);

}  // namespace flotilla::monitor
