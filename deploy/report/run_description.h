// What the monitor needs of a run (monitor/run_description.h), from its
// plan: the run, its ruleset and target, and a spatial world's tank and
// flow field. The monitor command, replay and an in-process recording all
// describe a run this way.
#pragma once

#include <string>

#include "deploy/io/run_plan.h"
#include "monitor/run_description.h"

namespace flotilla::deploy {

StatusOr<monitor::RunDescription> DescribeRun(const LoadedPlan& plan);
// The same from a serialized RunPlan (the run's description on the bus).
StatusOr<monitor::RunDescription> DescribeRunBytes(const std::string& plan);

}  // namespace flotilla::deploy
