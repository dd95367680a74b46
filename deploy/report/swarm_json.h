// What the processes of a swarm write into the run folder, as JSON: a
// world's report (world.json) and an agent host's figures (agent-K.json).
#pragma once

#include <nlohmann/json.hpp>

#include "agent/host_stats.h"
#include "world/world_report.h"

namespace flotilla::deploy {

nlohmann::json WorldReportJson(const world::WorldReport& r);
nlohmann::json HostStatsJson(const agent::HostStats& s, int host, int first_robot, int robots);

}  // namespace flotilla::deploy
