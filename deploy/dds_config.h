// Cyclone DDS configurations that `flotilla run` writes into a run folder
// under hub discovery (idl/README.md): unicast only on loopback, the world
// at participant index 0, observers (monitors, recorders) at the indexes
// after it, and every agent (with no index of its own) given those as its
// peers, so that each finds the world and the observers, and nobody else.
// Discovery is then O(processes), not O(processes^2).
#pragma once

#include <string>

namespace flotilla::deploy {

inline constexpr int kObserverSlots = 3;  // participant indexes 1..3

// DDSI 9.6.1: the unicast discovery port of participant `index` on `domain`.
int UnicastDiscoveryPort(int domain, int index);

enum class HubRole { kWorld, kAgent, kObserver };
// The configuration for one role; an observer's takes participant index
// `observer` (1..kObserverSlots): an observer tries each in turn until one
// is free.
std::string HubConfig(HubRole role, int domain, int observer = 1);
// The run folder's file of an observer's configuration.
std::string ObserverConfigName(int observer);

}  // namespace flotilla::deploy
