// DDS Security of a run (deploy/launch/run_security.h) on a real Cyclone domain
// with its shipped plugins: the run's credentials let its processes meet;
// a participant without them meets nobody, and one with them may write and
// read only what its permissions name.
#include "deploy/launch/run_security.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "idl/bus.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;
constexpr uint32_t kDomain = 6;

class RunSecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("CYCLONEDDS_URI", "file://" FLOTILLA_SOURCE_DIR "/deploy/cyclonedds.xml", 1);
    dir_ = new std::string((fs::temp_directory_path() / ("flotilla-security-" + std::to_string(getpid()))).string());
    fs::remove_all(*dir_);
    ASSERT_TRUE(WriteRunSecurity(*dir_, {kDomain, 77, 3}).ok());
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }

  static bus::Participant Secure(SecureProcess p, bus::Identity id) {
    auto files = SecurityFilesOf(*dir_, p);
    EXPECT_TRUE(files.ok()) << files.status().message();
    bus::BusOptions o;
    o.identity = id;
    o.security = *files;
    auto pp = bus::Participant::Create(kDomain, o);
    EXPECT_TRUE(pp.ok()) << pp.status().message();
    return std::move(pp).value();
  }

  static std::string* dir_;
};
std::string* RunSecurityTest::dir_ = nullptr;

TEST_F(RunSecurityTest, TheRunsFilesAreWrittenPrivately) {
  EXPECT_EQ(fs::status(*dir_).permissions() & fs::perms::all, fs::perms::owner_all);
  for (const char* name : {"world", "launcher", "monitor", "agent-0", "agent-2"}) {
    EXPECT_TRUE(fs::exists(fs::path(*dir_) / (std::string(name) + ".pem"))) << name;
    EXPECT_EQ(fs::status(fs::path(*dir_) / (std::string(name) + ".key.pem")).permissions() & fs::perms::all,
              fs::perms::owner_read | fs::perms::owner_write)
        << name;
  }
  EXPECT_FALSE(SecurityFilesOf(*dir_, {SecureRole::kAgent, 3}).ok());  // a process the run does not have
  EXPECT_FALSE(WriteRunSecurity(*dir_, {kDomain, 77, 3}).ok());        // never over another run's
}

// One identity per process (Cyclone's access control keeps one
// participant's permissions per process; and a participant without
// credentials cannot share a process with secure ones): each test here runs
// in its own process (ctest), and the swarm of secure processes meeting,
// with a stranger beside it, is HostileTest.ASecureSwarmHearsNoStranger.
TEST_F(RunSecurityTest, TheWorldMayWriteTheClockAndLatchStatesButNoRobotsStatus) {
  bus::Participant world = Secure({SecureRole::kWorld, 0}, {bus::Role::kWorld, 77, -1});
  EXPECT_TRUE(world.Writer(bus::Topic::kClock, {}).ok());
  EXPECT_TRUE(world.Writer(bus::Topic::kLatchState, {bus::HostPartition(2)}).ok());
  EXPECT_TRUE(world.Reader(bus::Topic::kLatchRequest, {bus::kWorldPartition}).ok());
  EXPECT_TRUE(world.Reader(bus::Topic::kRunControl, {}).ok());
  EXPECT_FALSE(world.Writer(bus::Topic::kRobotStatus, {}).ok());
  EXPECT_FALSE(world.Writer(bus::Topic::kRunControl, {}).ok());
  EXPECT_FALSE(world.Writer(bus::Topic::kLatchRequest, {bus::kWorldPartition}).ok());
}

TEST_F(RunSecurityTest, AnAgentMayWriteAndReadOnlyWhatItsPermissionsName) {
  bus::Participant agent = Secure({SecureRole::kAgent, 1}, {bus::Role::kAgent, 77, 1});
  // Its own: status, requests to the world, links to peers, its partition.
  EXPECT_TRUE(agent.Writer(bus::Topic::kRobotStatus, {}).ok());
  EXPECT_TRUE(agent.Writer(bus::Topic::kLatchRequest, {bus::kWorldPartition}).ok());
  EXPECT_TRUE(agent.Writer(bus::Topic::kLink, {bus::HostPartition(2)}).ok());
  EXPECT_TRUE(agent.Reader(bus::Topic::kLatchState, {bus::HostPartition(1)}).ok());
  // Not the world's: the clock, latch states, the roster, run controls;
  // nor another process's partition.
  EXPECT_FALSE(agent.Writer(bus::Topic::kClock, {}).ok());
  EXPECT_FALSE(agent.Writer(bus::Topic::kLatchState, {bus::HostPartition(2)}).ok());
  EXPECT_FALSE(agent.Writer(bus::Topic::kRoster, {}).ok());
  EXPECT_FALSE(agent.Writer(bus::Topic::kRunControl, {}).ok());
  EXPECT_FALSE(agent.Reader(bus::Topic::kLatchState, {bus::HostPartition(2)}).ok());
  EXPECT_FALSE(agent.Reader(bus::Topic::kLink, {bus::HostPartition(2)}).ok());
}

TEST_F(RunSecurityTest, ACertificateWithAnotherProcesssPermissionsIsRefused) {
  auto files = SecurityFilesOf(*dir_, {SecureRole::kAgent, 1});
  auto world = SecurityFilesOf(*dir_, {SecureRole::kWorld, 0});
  ASSERT_TRUE(files.ok() && world.ok());
  files->permissions = world->permissions;  // agent 1 claiming the world's grant
  bus::BusOptions o;
  o.security = *files;
  EXPECT_FALSE(bus::Participant::Create(kDomain, o).ok());
}

}  // namespace
}  // namespace flotilla::deploy
