// `flotilla monitor` and `flotilla run --dashboard` on bad input, and the
// hub discovery configurations `flotilla run` writes (real Cyclone DDS
// participants take them). (The dashboard itself: tests/e2e and
// tests/monitor.)
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "deploy/launch/dds_config.h"
#include "idl/bus.h"
#include "tests/deploy/flotilla_process.h"

namespace {

using namespace flotilla::testing;

TEST(MonitorCliTest, ARunFolderOrADomainAndNothingElse) {
  Result r = Flotilla("monitor");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("give a run folder or --domain D"), std::string::npos) << r.err;
  r = Flotilla("monitor " + TempDir() + " --domain 5");
  EXPECT_EQ(r.code, 2);
  // A folder of its own: other tests of this binary leave a plan in TempDir().
  const std::string empty = TempDir() + "/no-run";
  std::filesystem::create_directories(empty);
  r = Flotilla("monitor " + empty);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not a run folder (no plan.textproto)"), std::string::npos) << r.err;
  r = Flotilla("monitor --domain 300");
  EXPECT_EQ(r.code, 2);
  r = Flotilla("monitor --domain 5 --listen nowhere");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("give ADDR:PORT"), std::string::npos) << r.err;
  r = Flotilla("monitor --domain 5 --frame-rate 0");
  EXPECT_EQ(r.code, 2);
}

TEST(MonitorCliTest, ABrokenPlanNamesItsPlace) {
  const std::string dir = TempDir() + "/broken-run";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/plan.textproto") << "run_id: 1\nmodules: 1\n";
  const Result r = Flotilla("monitor " + dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(dir + "/plan.textproto"), std::string::npos) << r.err;
}

TEST(MonitorCliTest, ATakenPortIsRefusedBeforeAnythingRuns) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa), 0);
  ASSERT_EQ(listen(fd, 1), 0);
  socklen_t len = sizeof sa;
  getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len);
  const int port = ntohs(sa.sin_port);
  const Result r = Flotilla("monitor --domain 5 --listen 127.0.0.1:" + std::to_string(port));
  close(fd);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("is the port taken?"), std::string::npos) << r.err;
}

TEST(MonitorCliTest, TheDashboardPortIsANumber) {
  const Result r = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --dashboard=eighty");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--dashboard: must be a number (got eighty)"), std::string::npos) << r.err;
  const Result far = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --dashboard=70000");
  EXPECT_EQ(far.code, 2);
  EXPECT_NE(far.err.find("must be from 0 to 65535 (got 70000)"), std::string::npos) << far.err;
  const Result token = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --require-token");
  EXPECT_EQ(token.code, 2);
  EXPECT_NE(token.err.find("--require-token: is for --dashboard"), std::string::npos) << token.err;
}

// A bound is said in words, never as CLI11's range of doubles, and a
// mistyped flag gets the one it was meant to be.
TEST(MonitorCliTest, BadValuesAndMistypedFlagsAreSaidPlainly) {
  const std::string chain = Source("deploy/scenarios/swarm_chain.textproto");
  const Result wall = Flotilla("run " + chain + " --wall-limit -5");
  EXPECT_EQ(wall.code, 2);
  EXPECT_NE(wall.err.find("--wall-limit: must be ≥ 0 (got -5)"), std::string::npos) << wall.err;
  EXPECT_EQ(wall.err.find("1797693"), std::string::npos) << wall.err;
  const Result speed = Flotilla("replay nowhere.mcap --speed 0");
  EXPECT_EQ(speed.code, 2);
  EXPECT_NE(speed.err.find("--speed: must be > 0 (got 0)"), std::string::npos) << speed.err;
  const Result typo = Flotilla("run " + chain + " --modles 12");
  EXPECT_EQ(typo.code, 2);
  EXPECT_NE(typo.err.find("--modles: did you mean --modules?"), std::string::npos) << typo.err;
  const Result far = Flotilla("run " + chain + " --zzzzzzzz 1");
  EXPECT_EQ(far.code, 2);
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;
}

// The configurations of hub discovery are ones Cyclone takes, with the
// indexes and peers the design says (idl/README.md).
TEST(DdsConfigTest, HubConfigurationsAreTakenByCyclone) {
  using flotilla::deploy::HubConfig;
  using flotilla::deploy::HubRole;
  EXPECT_EQ(flotilla::deploy::UnicastDiscoveryPort(0, 0), 7410);
  EXPECT_EQ(flotilla::deploy::UnicastDiscoveryPort(1, 2), 7664);
  const std::string agent = HubConfig(HubRole::kAgent, 7);
  for (int i = 0; i <= flotilla::deploy::kObserverSlots; ++i) {
    EXPECT_NE(agent.find("127.0.0.1:" + std::to_string(flotilla::deploy::UnicastDiscoveryPort(7, i))), std::string::npos)
        << agent;
  }
  EXPECT_NE(HubConfig(HubRole::kObserver, 7, 2).find("<ParticipantIndex>2</ParticipantIndex>"), std::string::npos);
  // A participant starts with each (on a domain of its own).
  for (const std::string& cfg : {HubConfig(HubRole::kWorld, 22), HubConfig(HubRole::kAgent, 22),
                                 HubConfig(HubRole::kObserver, 22, 1)}) {
    const std::string path = Write("hub.xml", cfg);
    setenv("CYCLONEDDS_URI", ("file://" + path).c_str(), 1);
    auto pp = flotilla::bus::Participant::Create(22);
    EXPECT_TRUE(pp.ok()) << pp.status().message() << "\n" << cfg;
  }
}

// Over several hosts each process binds its host's address and peers with
// the world's and the observers' hosts; Cyclone takes the interface by
// address (here loopback's, the one address this test may use).
TEST(DdsConfigTest, HostConfigurationsBindTheirAddressAndPeerTheHubs) {
  using flotilla::deploy::HubConfig;
  using flotilla::deploy::HubRole;
  const flotilla::deploy::HubNetwork net{"10.1.0.3", "10.1.0.1", "10.1.0.2"};
  const std::string agent = HubConfig(HubRole::kAgent, 7, 1, net);
  EXPECT_NE(agent.find("<NetworkInterface address=\"10.1.0.3\"/>"), std::string::npos) << agent;
  EXPECT_NE(agent.find("10.1.0.1:" + std::to_string(flotilla::deploy::UnicastDiscoveryPort(7, 0))), std::string::npos);
  for (int i = 1; i <= flotilla::deploy::kObserverSlots; ++i) {
    EXPECT_NE(agent.find("10.1.0.2:" + std::to_string(flotilla::deploy::UnicastDiscoveryPort(7, i))), std::string::npos)
        << agent;
  }
  EXPECT_EQ(agent.find("127.0.0.1"), std::string::npos) << agent;
  EXPECT_EQ(agent.find("10.1.0.3:"), std::string::npos) << agent;
  EXPECT_NE(HubConfig(HubRole::kObserver, 7, 2, net).find("10.1.0.1:"), std::string::npos);
  // The monitor on another host than the launcher's: the launcher's
  // observer indexes too, for a late monitor there; once when they are one.
  const std::string late = HubConfig(HubRole::kAgent, 7, 1, {"10.1.0.3", "10.1.0.1", "10.1.0.2", "10.1.0.4"});
  const std::string one = HubConfig(HubRole::kAgent, 7, 1, {"10.1.0.3", "10.1.0.1", "10.1.0.2", "10.1.0.2"});
  for (int i = 1; i <= flotilla::deploy::kObserverSlots; ++i) {
    const std::string port = ":" + std::to_string(flotilla::deploy::UnicastDiscoveryPort(7, i));
    EXPECT_NE(late.find("10.1.0.2" + port), std::string::npos) << late;
    EXPECT_NE(late.find("10.1.0.4" + port), std::string::npos) << late;
    EXPECT_EQ(one, agent);
  }
  // The loopback default is what a one-host run has always written.
  EXPECT_NE(HubConfig(HubRole::kWorld, 7).find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  const flotilla::deploy::HubNetwork loopback{"127.0.0.1", "127.0.0.1", "127.0.0.1"};
  for (const std::string& cfg : {HubConfig(HubRole::kWorld, 1, 1, loopback), HubConfig(HubRole::kAgent, 1, 1, loopback)}) {
    const std::string path = Write("host.xml", cfg);
    setenv("CYCLONEDDS_URI", ("file://" + path).c_str(), 1);
    auto pp = flotilla::bus::Participant::Create(1);
    EXPECT_TRUE(pp.ok()) << pp.status().message() << "\n" << cfg;
  }
  // Cyclone reads the address: one no interface here has is refused.
  const std::string elsewhere = Write("elsewhere.xml", HubConfig(HubRole::kWorld, 1, 1, {"192.0.2.77"}));
  setenv("CYCLONEDDS_URI", ("file://" + elsewhere).c_str(), 1);
  EXPECT_FALSE(flotilla::bus::Participant::Create(1).ok());
  unsetenv("CYCLONEDDS_URI");  // not left to the tests after this one in the same binary
}

}  // namespace
