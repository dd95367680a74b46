#include "deploy/dds_config.h"

namespace flotilla::deploy {

int UnicastDiscoveryPort(int domain, int index) { return 7400 + 250 * domain + 10 + 2 * index; }

std::string ObserverConfigName(int observer) { return "dds-observer-" + std::to_string(observer) + ".xml"; }

std::string HubConfig(HubRole role, int domain, int observer) {
  std::string discovery;
  switch (role) {
    case HubRole::kWorld:
      discovery = "<ParticipantIndex>0</ParticipantIndex>";
      break;
    case HubRole::kObserver:
      discovery = "<ParticipantIndex>" + std::to_string(observer) + "</ParticipantIndex><Peers><Peer Address=\"127.0.0.1:" +
                  std::to_string(UnicastDiscoveryPort(domain, 0)) + "\"/></Peers>";
      break;
    case HubRole::kAgent:
      discovery = "<ParticipantIndex>none</ParticipantIndex><Peers>";
      for (int i = 0; i <= kObserverSlots; ++i) {
        discovery += "<Peer Address=\"127.0.0.1:" + std::to_string(UnicastDiscoveryPort(domain, i)) + "\"/>";
      }
      // Observers that start late hear from every agent this often.
      discovery += "</Peers><SPDPInterval>2s</SPDPInterval>";
      break;
  }
  return std::string("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<CycloneDDS xmlns=\"https://cdds.io/config\">\n"
                     "  <Domain Id=\"any\">\n    <General>\n      <Interfaces><NetworkInterface name=\"lo\"/></Interfaces>\n"
                     "      <AllowMulticast>false</AllowMulticast>\n    </General>\n    <Discovery>") +
         discovery + "</Discovery>\n  </Domain>\n</CycloneDDS>\n";
}

}  // namespace flotilla::deploy
