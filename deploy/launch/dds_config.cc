#include "deploy/launch/dds_config.h"

namespace flotilla::deploy {

int UnicastDiscoveryPort(int domain, int index) { return 7400 + 250 * domain + 10 + 2 * index; }

std::string ObserverConfigName(int observer) { return "dds-observer-" + std::to_string(observer) + ".xml"; }

std::string HubConfig(HubRole role, int domain, int observer, const HubNetwork& net) {
  auto peer = [domain](const std::string& address, int index) {
    return "<Peer Address=\"" + address + ":" + std::to_string(UnicastDiscoveryPort(domain, index)) + "\"/>";
  };
  std::string discovery;
  switch (role) {
    case HubRole::kWorld:
      discovery = "<ParticipantIndex>0</ParticipantIndex>";
      break;
    case HubRole::kObserver:
      discovery = "<ParticipantIndex>" + std::to_string(observer) + "</ParticipantIndex><Peers>" +
                  peer(net.world_address, 0) + "</Peers>";
      break;
    case HubRole::kAgent:
      discovery = "<ParticipantIndex>none</ParticipantIndex><Peers>";
      discovery += peer(net.world_address, 0);
      for (int i = 1; i <= kObserverSlots; ++i) discovery += peer(net.observer_address, i);
      if (!net.late_observer_address.empty() && net.late_observer_address != net.observer_address) {
        for (int i = 1; i <= kObserverSlots; ++i) discovery += peer(net.late_observer_address, i);
      }
      // Observers that start late hear from every agent this often.
      discovery += "</Peers><SPDPInterval>2s</SPDPInterval>";
      break;
  }
  const std::string interface = net.interface_address.empty()
                                    ? std::string("<NetworkInterface name=\"lo\"/>")
                                    : "<NetworkInterface address=\"" + net.interface_address + "\"/>";
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<CycloneDDS xmlns=\"https://cdds.io/config\">\n"
         "  <Domain Id=\"any\">\n    <General>\n      <Interfaces>" +
         interface +
         "</Interfaces>\n"
         "      <AllowMulticast>false</AllowMulticast>\n    </General>\n    <Discovery>" +
         discovery + "</Discovery>\n  </Domain>\n</CycloneDDS>\n";
}

}  // namespace flotilla::deploy
