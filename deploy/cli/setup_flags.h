// The flags `flotilla sim` and `flotilla run` share, each declared once with
// one help text and the default it resolves to when neither it nor the
// scenario gives a value (the defaults are the option structs' own:
// world::AgentOptions, agent::ControllerOptions, SwarmOptions).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "deploy/io/scenario_io.h"

namespace flotilla::deploy {

// What the swarm is: --algo, --smax, --modules, --seed.
void AddSwarmFlags(CLI::App& cmd, SimOverrides& o);

// How the robots meet and talk (the agent level, and a swarm of processes):
// --encounter-rate, --link-delay, --loss, --duplication, --reordering,
// --link-rate, --unlink-rate, --retry, --latch-timeout, --protocol. `scope`
// starts each help text (`sim`'s "Agents: ": these apply to its agent level).
void AddLinkFlags(CLI::App& cmd, SimOverrides& o, const std::string& scope);

}  // namespace flotilla::deploy
