// `flotilla flow` and the tank's scenario fields: round trips, and bad input
// named by file and line.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/deploy/flotilla_process.h"

namespace {

using namespace flotilla::testing;

TEST(FlowCliTest, AFieldGoesOutAndComesBackAndATrackGivesAField) {
  const std::string dir = TempDir();
  Result r = Flotilla("flow show -o " + dir + "/f.csv --svg " + dir + "/f.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("50 x 50 cells, mean speed 0.150"), std::string::npos) << r.out;
  r = Flotilla("flow show --field " + dir + "/f.csv -o " + dir + "/g.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("mean speed 0.150"), std::string::npos) << r.out;
  r = Flotilla("flow track --field " + dir + "/f.csv -o " + dir + "/t.csv --duration 300 --tracks 3");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Flotilla("flow from-trajectory " + dir + "/t.csv -o " + dir + "/d.csv --svg " + dir + "/d.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("cells observed"), std::string::npos) << r.out;
  // The paper's check, as a round trip: a globe simulated in the field
  // derived from the track moves as the tracked one did (KS < 0.2).
  r = Flotilla("flow calibrate " + dir + "/t.csv --field " + dir + "/d.csv --body globe");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("step length: KS distance"), std::string::npos) << r.out;
  // A Lily with the paper's 50 mN is livelier than a 5 mN globe: reported, and exit 1.
  r = Flotilla("flow calibrate " + dir + "/t.csv --field " + dir + "/d.csv");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("ABOVE"), std::string::npos) << r.out;
}

TEST(FlowCliTest, BadFieldsTracksAndTanksNameTheirPlace) {
  const std::string field = Write("bad_field.csv", "i,j,x_m,y_m,vx_ms,vy_ms\n0,0,-0.3,-0.3,0,0\n1,0,0.3,-0.3,zero,0\n");
  Result r = Flotilla("flow show --field " + field + " -o " + TempDir() + "/never.csv");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(field + ":3: \"zero\" is not a number"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(TempDir() + "/never.csv"));
  const std::string track = Write("bad_track.csv", "track,t_s,x_m,y_m\n0,0,0,0\n0,1,0,0\n0,0.5,0,0\n");
  r = Flotilla("flow from-trajectory " + track + " -o " + TempDir() + "/never.csv");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(track + ":4: time 0.5 s does not follow"), std::string::npos) << r.err;
  const std::string tank = Write("bad_tank.textproto", "target_file: \"" + kChain +
                                                          "\"\nworld: \"tank\"\ntank {\n  side_m: -1\n}\n");
  r = Flotilla("sim " + tank);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(tank + ":4:3: tank.side_m: must be > 0"), std::string::npos) << r.err;
  r = Flotilla("sim " + tank + " --world lake");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown world \"lake\""), std::string::npos) << r.err;
  const std::string crowd = Write("crowd.textproto", "target_file: \"" + kChain + "\"\nworld: \"tank\"\nmodules: 1000\n");
  r = Flotilla("sim " + crowd);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("1000 modules do not fit a tank"), std::string::npos) << r.err;
}

TEST(FlowCliTest, TheTankSimulatesInProcess) {
  Result r = Flotilla("sim " + Source("deploy/scenarios/tank_chain.textproto") + " --runs 1 --duration 120 --compare rgs");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("24 robots in the tank"), std::string::npos) << r.out;
}

}  // namespace
