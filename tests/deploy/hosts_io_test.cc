// Hosts files: what a valid one resolves to, every bad value named at its
// file:line:col before anything starts, and the robots placed on the hosts.
#include "deploy/io/hosts_io.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;

// A folder of its own with an identity file in it, as a user's.
class HostsIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("flotilla-hosts-" + std::to_string(getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    Write("id_lab", "not a real key\n");
    chmod((dir_ / "id_lab").c_str(), 0600);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
  StatusOr<HostsFile> Load(const std::string& text) { return LoadHosts(Write("hosts.textproto", text)); }
  void ExpectError(const std::string& text, int line, const std::string& what) {
    auto h = Load(text);
    ASSERT_FALSE(h.ok()) << "accepted:\n" << text;
    EXPECT_EQ(h.status().code(), Status::Code::kInvalidArgument);
    const std::string at = (dir_ / "hosts.textproto").string() + ":" + std::to_string(line) + ":";
    EXPECT_EQ(h.status().message().rfind(at, 0), 0u) << h.status().message();
    EXPECT_NE(h.status().message().find(what), std::string::npos) << h.status().message();
  }

  fs::path dir_;
};

const char* kLab =
    "host { name: \"desk\" address: \"10.0.0.1\" local {} }\n"
    "host { name: \"board-1\" address: \"10.0.0.2\" robots: 10\n"
    "       ssh { user: \"lab\" identity_file: \"id_lab\" option: \"ConnectTimeout=5\" } install_dir: \"/opt/flotilla/bin\" }\n"
    "host { name: \"board-2\" address: \"10.0.0.3\" ssh { host: \"board-2.lab\" port: 2222 } }\n"
    "world_host: \"desk\"\n";

TEST_F(HostsIoTest, ALabOfThreeHostsResolves) {
  auto h = Load(kLab);
  ASSERT_TRUE(h.ok()) << h.status();
  ASSERT_EQ(h->hosts.size(), 3u);
  EXPECT_TRUE(h->hosts[0].local);
  const HostSpec& b1 = h->hosts[1];
  EXPECT_FALSE(b1.local);
  EXPECT_EQ(b1.ssh.user, "lab");
  EXPECT_EQ(b1.ssh.host, "10.0.0.2");  // the address, when no ssh host is given
  EXPECT_EQ(b1.ssh.port, 22);
  EXPECT_EQ(b1.ssh.identity_file, (dir_ / "id_lab").string());  // relative to the hosts file
  EXPECT_EQ(b1.ssh.options, std::vector<std::string>{"ConnectTimeout=5"});
  EXPECT_EQ(b1.install_dir, "/opt/flotilla/bin");
  EXPECT_EQ(h->hosts[2].ssh.host, "board-2.lab");
  EXPECT_EQ(h->hosts[2].ssh.port, 2222);
  EXPECT_EQ(h->world, 0);
  EXPECT_EQ(h->monitor, 0);  // the local host's, when not given
  // The world on a board: the monitor stays the launcher's.
  std::string board = kLab;
  board.replace(board.find("world_host: \"desk\""), 18, "world_host: \"board-1\"");
  h = Load(board);
  ASSERT_TRUE(h.ok()) << h.status();
  EXPECT_EQ(h->world, 1);
  EXPECT_EQ(h->monitor, 0);
}

TEST_F(HostsIoTest, EveryBadValueIsNamedAtItsLine) {
  const std::string desk = "host { name: \"desk\" address: \"10.0.0.1\" local {} }\n";
  auto ssh = [](const std::string& name, const std::string& address, const std::string& inner) {
    return "host {\n  name: \"" + name + "\"\n  address: \"" + address + "\"\n  ssh { " + inner + " }\n}\n";
  };
  ExpectError(desk + desk, 2, "a second host named desk");
  ExpectError(desk + ssh("b", "10.0.0.1", ""), 4, "the address of another host");
  ExpectError(desk + ssh("b", "10.0.0.300", ""), 4, "not an IPv4 address");
  ExpectError(desk + ssh("b", "239.1.2.3", ""), 4, "multicast");
  ExpectError(desk + "host {\n name: \"b\"\n address: \"10.0.0.2\"\n}\n", 3, "neither how to reach it");
  ExpectError(desk + "host {\n name: \"b\"\n address: \"10.0.0.2\"\n local {}\n}\n", 5, "a second local host");
  ExpectError(desk + "host {\n name: \"a b\"\n address: \"10.0.0.2\"\n local {}\n}\n", 3, "needs a name");
  // What reaches ssh's command line is one plain word, never an option.
  ExpectError(desk + ssh("b", "10.0.0.2", "host: \"-oProxyCommand=x\""), 5, "not a plain host name");
  ExpectError(desk + ssh("b", "10.0.0.2", "user: \"lab;reboot\""), 5, "not a plain name");
  ExpectError(desk + ssh("b", "10.0.0.2", "option: \"ProxyCommand=sh -c x\""), 5, "not KEY=VALUE");
  ExpectError(desk + ssh("b", "10.0.0.2", "port: 70000"), 5, "not a port");
  // ssh takes an option's first value, and the launcher's come first: one
  // of those in `option` would be silently overridden, so it names its field.
  ExpectError(desk + ssh("b", "10.0.0.2", "option: \"Port=1\""), 5, "the ssh block's `port` field");
  ExpectError(desk + ssh("b", "10.0.0.2", "option: \"port=1\""), 5, "overridden by the launcher's own");
  ExpectError(desk + ssh("b", "10.0.0.2", "option: \"User=x\""), 5, "`user` field");
  ExpectError(desk + ssh("b", "10.0.0.2", "option: \"HostName=x\""), 5, "`host` field");
  ExpectError(desk + ssh("b", "10.0.0.2", "option: \"IdentityFile=x\""), 5, "`identity_file` field");
  ExpectError(desk + ssh("b", "10.0.0.2", "option: \"BatchMode=no\""), 5, "never waits for a password");
  ExpectError(desk + ssh("b", "10.0.0.2", "identity_file: \"nowhere\""), 5, "no identity file");
  Write("id_open", "key\n");
  chmod((dir_ / "id_open").c_str(), 0644);
  ExpectError(desk + ssh("b", "10.0.0.2", "identity_file: \"id_open\""), 5, "permissions 0644");
  ExpectError(desk + "host { name: \"b\" address: \"10.0.0.2\" local {}\n install_dir: \"opt/bin\" }\n", 3,
              "absolute path");
  ExpectError(desk + "world_host: \"lab\"\n", 2, "world_host \"lab\" is none of the hosts");
  ExpectError(desk + "monitor_host: \"lab\"\n", 2, "monitor_host");
  auto none = Load("world_host: \"x\"\n");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no host"), std::string::npos) << none.status().message();
  auto typo = Load(desk + "hots { }\n");
  ASSERT_FALSE(typo.ok());
  EXPECT_NE(typo.status().message().find(":2:"), std::string::npos) << typo.status().message();
}

// The shipped example parses (its key is the user's to make: it is refused
// when missing, and named).
TEST_F(HostsIoTest, TheShippedExampleIsAValidFileButForItsKey) {
  const std::string example = std::string(FLOTILLA_SOURCE_DIR) + "/deploy/hosts/lab3.textproto";
  fs::copy_file(example, dir_ / "lab3.textproto");
  fs::remove(dir_ / "id_lab");
  auto without = LoadHosts((dir_ / "lab3.textproto").string());
  ASSERT_FALSE(without.ok());
  EXPECT_NE(without.status().message().find("no identity file " + (dir_ / "id_lab").string()), std::string::npos)
      << without.status().message();
  Write("id_lab", "key\n");
  chmod((dir_ / "id_lab").c_str(), 0600);
  auto with = LoadHosts((dir_ / "lab3.textproto").string());
  ASSERT_TRUE(with.ok()) << with.status();
  EXPECT_EQ(with->hosts.size(), 3u);
  auto p = PlaceRobots(*with, 24, 1);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ((*p)[0].robots, 4);
  EXPECT_EQ((*p)[1].robots + (*p)[2].robots, 20);
  EXPECT_EQ((*p)[2].processes, 8);
}

TEST_F(HostsIoTest, RobotsArePlacedInOrderAndTheRestShared) {
  auto h = Load(kLab);
  ASSERT_TRUE(h.ok()) << h.status();
  // board-1 takes its 10; desk and board-2 share the other 15 (8 and 7).
  auto p = PlaceRobots(*h, 25, 1);
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_EQ(p->size(), 3u);
  EXPECT_EQ((*p)[0].first_robot, 0);
  EXPECT_EQ((*p)[0].robots, 8);
  EXPECT_EQ((*p)[1].first_robot, 8);
  EXPECT_EQ((*p)[1].robots, 10);
  EXPECT_EQ((*p)[2].first_robot, 18);
  EXPECT_EQ((*p)[2].robots, 7);
  EXPECT_EQ((*p)[2].first_process, 18);
  EXPECT_EQ((*p)[2].processes, 7);
  // In processes of 4 robots: board-1's 10 is not a whole number of them;
  // with 12, desk and board-2 share the other 4 processes (2 and 2), the
  // last of which holds one robot.
  auto split = PlaceRobots(*h, 25, 4);
  ASSERT_FALSE(split.ok());
  EXPECT_NE(split.status().message().find("host board-1 takes 10 robots, not a whole number of agent processes of 4"),
            std::string::npos)
      << split.status().message();
  auto twelve = Load(std::string(kLab).replace(std::string(kLab).find("robots: 10"), 10, "robots: 12"));
  ASSERT_TRUE(twelve.ok()) << twelve.status();
  auto fours = PlaceRobots(*twelve, 25, 4);
  ASSERT_TRUE(fours.ok()) << fours.status();
  EXPECT_EQ((*fours)[0].processes, 2);
  EXPECT_EQ((*fours)[0].robots, 8);
  EXPECT_EQ((*fours)[1].first_process, 2);
  EXPECT_EQ((*fours)[1].robots, 12);
  EXPECT_EQ((*fours)[2].first_process, 5);
  EXPECT_EQ((*fours)[2].processes, 2);
  EXPECT_EQ((*fours)[2].robots, 5);
  // More than the swarm has, and fewer with nobody to take the rest.
  auto over = PlaceRobots(*h, 9, 1);
  ASSERT_FALSE(over.ok());
  EXPECT_NE(over.status().message().find("take 10 robots, more than the swarm's 9"), std::string::npos);
  auto fixed = Load("host { name: \"a\" address: \"10.0.0.1\" local {} robots: 4 }\n");
  ASSERT_TRUE(fixed.ok()) << fixed.status();
  auto under = PlaceRobots(*fixed, 6, 1);
  ASSERT_FALSE(under.ok());
  EXPECT_NE(under.status().message().find("give a host robots: 0 to take the rest"), std::string::npos);
  EXPECT_TRUE(PlaceRobots(*fixed, 4, 1).ok());
}

}  // namespace
}  // namespace flotilla::deploy
