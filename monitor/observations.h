// The tracker's observations from their Protobuf mirrors (what the bus
// observer takes, and what recordings hold), so that a live run and a
// replay feed the tracker the same way.
#pragma once

#include "flotilla.pb.h"
#include "monitor/tracker.h"

namespace flotilla::monitor {

RobotObs ToObs(const pb::RobotStatus& s);
// `wall_s`: when it was heard (the monitor's clock), for wall latencies.
RuleObs ToObs(const pb::RuleEvent& e, double wall_s);
WorldObs ToObs(const pb::WorldStatus& w);

}  // namespace flotilla::monitor
