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

// Where a run's processes meet: on one machine, loopback; over several
// hosts (deploy/io/hosts_io.h), each process binds its host's address and
// peers with the world's and the observers' hosts.
struct HubNetwork {
  std::string interface_address;  // the address to bind; empty: the loopback interface
  std::string world_address = "127.0.0.1";
  std::string observer_address = "127.0.0.1";
  // Agents also peer this host's observer indexes: the launcher's, when the
  // run's monitor is on another, so that a late `flotilla monitor RUN_DIR`
  // there is heard too. Empty: none.
  std::string late_observer_address = {};
};

// The configuration for one role; an observer's takes participant index
// `observer` (1..kObserverSlots): an observer tries each in turn until one
// is free.
std::string HubConfig(HubRole role, int domain, int observer = 1, const HubNetwork& net = {});
// The run folder's file of an observer's configuration.
std::string ObserverConfigName(int observer);

}  // namespace flotilla::deploy
