// Schedules as people write them (a scenario's interventions, a schedule
// file, a sweep of their times) and as a run plan and a history carry them.
#include "deploy/io/schedule_io.h"

#include <gtest/gtest.h>

#include <google/protobuf/text_format.h>

#include <filesystem>

#include "deploy/io/history_io.h"
#include "deploy/io/run_plan.h"
#include "deploy/io/scenario_io.h"
#include "deploy/study/sweep.h"
#include "tests/deploy/flotilla_process.h"

namespace {

using namespace flotilla::testing;
namespace deploy = flotilla::deploy;
using flotilla::agent::Intervention;

std::string Scenario(const std::string& name, const std::string& interventions) {
  return Write(name, "target_file: \"" + kChain + "\"\nmodules: 12\nagents { link { delay: \"const:0.5\" loss: 0.1 } }\n" +
                         interventions);
}

TEST(ScheduleIoTest, AScenariosInterventionsAreResolvedInTimeOrder) {
  const std::string path = Scenario("schedule_ok.textproto",
                                    "intervention { at_s: 900 robots: \"3\" kill: true }\n"
                                    "intervention { at_s: 600 robots: \"0-5\" link { delay: \"uniform:1,2\" } }\n"
                                    "intervention { at_s: 1200 robots: \"0-5\" restore_link: true }\n");
  auto s = deploy::LoadSimSetup(path, {});
  ASSERT_TRUE(s.ok()) << s.status();
  const std::vector<Intervention>& x = s->agent.interventions;
  ASSERT_EQ(x.size(), 3u);
  EXPECT_EQ(x[0].kind, Intervention::Kind::kLink);
  EXPECT_DOUBLE_EQ(x[0].at_s, 600);
  EXPECT_EQ(x[0].link.delay.kind, flotilla::agent::DelaySpec::Kind::kUniform);
  EXPECT_DOUBLE_EQ(x[0].link.loss, 0.1) << "what a change leaves unset is the scenario's link";
  EXPECT_EQ(x[1].kind, Intervention::Kind::kKill);
  EXPECT_EQ(x[2].kind, Intervention::Kind::kRestoreLink);

  // Through a run plan and back, exactly.
  const flotilla::pb::RunPlan plan = deploy::MakeRunPlan(*s, 7, 8, "/tmp/x");
  ASSERT_EQ(plan.intervention_size(), 3);
  auto loaded = deploy::ParseRunPlan(plan.SerializeAsString(), "plan.pb");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_EQ(loaded->interventions.size(), 3u);
  EXPECT_EQ(loaded->interventions[0].Describe(), x[0].Describe());
  EXPECT_DOUBLE_EQ(loaded->interventions[0].link.delay.b, 2);
  EXPECT_EQ(loaded->interventions[1].robots.ToString(), "3");
  // A plan's change that leaves a field unset is refused (a plan is resolved).
  flotilla::pb::RunPlan cut = plan;
  cut.mutable_intervention(0)->mutable_link()->clear_loss();
  auto r = deploy::ParseRunPlan(cut.SerializeAsString(), "plan.pb");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("sets every field"), std::string::npos) << r.status();
}

TEST(ScheduleIoTest, EveryBadInterventionNamesItsPlace) {
  struct Case {
    const char* text;
    const char* what;
  };
  for (const Case& c : {Case{"intervention { at_s: -1 kill: true robots: \"1\" }", "at_s must be"},
                        Case{"intervention { at_s: 5 }", "an intervention does something"},
                        Case{"intervention { at_s: 5 kill: true }", "a kill names its robots"},
                        Case{"intervention { at_s: 5 kill: false robots: \"1\" }", "kill: false does nothing"},
                        Case{"intervention { at_s: 5 robots: \"12\" kill: true }", "robot 12 is not in the swarm"},
                        Case{"intervention { at_s: 5 robots: \"3-1\" kill: true }", "runs backwards"},
                        Case{"intervention { at_s: 5 link { delay: \"fast\" } }", "delay \"fast\""},
                        Case{"intervention { at_s: 5 link { loss: 2 } }", "loss: a probability"},
                        Case{"intervention { at_s: 5 link { rate_hz: -1 } }", "rate_hz must be >= 0"},
                        Case{"intervention { at_s: 5 link { delay_model { a: 1 } } }", "delay_model is a run plan's"}}) {
    const std::string path = Scenario("schedule_bad.textproto", std::string("\n\n") + c.text + "\n");
    auto s = deploy::LoadSimSetup(path, {});
    ASSERT_FALSE(s.ok()) << c.text;
    EXPECT_NE(s.status().message().find(path + ":6:1: "), std::string::npos) << s.status();
    EXPECT_NE(s.status().message().find(c.what), std::string::npos) << s.status();
  }
}

// --schedule FILE stands in for the scenario's; a sweep sets a time by the
// intervention's place as written.
TEST(ScheduleIoTest, AScheduleFileAndASweepOfItsTimes) {
  const std::string scenario = Scenario("schedule_base.textproto", "intervention { at_s: 1 robots: \"1\" kill: true }\n");
  const std::string file = Write("schedule_file.textproto",
                                 "intervention { at_s: 50 robots: \"0-1\" link { delay: \"const:2\" } }\n"
                                 "intervention { at_s: 70 restore_link: true }\n");
  deploy::SimOverrides ov;
  ov.schedule_path = file;
  auto sweep = deploy::ParseSweep("intervention.1.at_s=20,90");
  ASSERT_TRUE(sweep.ok()) << sweep.status();
  ASSERT_TRUE(deploy::ApplySweep(*sweep, 20, ov).ok());
  auto s = deploy::LoadSimSetup(scenario, ov);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->agent.interventions.size(), 2u) << "the file's, not the scenario's";
  EXPECT_EQ(s->agent.interventions[0].kind, Intervention::Kind::kRestoreLink) << "at 20 s now, first";
  EXPECT_DOUBLE_EQ(s->agent.interventions[0].at_s, 20);

  deploy::SimOverrides beyond;
  beyond.schedule_path = file;
  beyond.intervention_at_s[2] = 5;
  auto b = deploy::LoadSimSetup(scenario, beyond);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("intervention.2.at_s: the schedule has 2 interventions"), std::string::npos)
      << b.status();
  EXPECT_FALSE(deploy::ParseSweep("intervention.x.at_s=1").ok());
  EXPECT_FALSE(deploy::ParseSweep("intervention.1.at=1").ok());

  const std::string broken = Write("schedule_broken.textproto", "intervention { at_s: 5 kil: true }\n");
  deploy::SimOverrides bad;
  bad.schedule_path = broken;
  auto e = deploy::LoadSimSetup(scenario, bad);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find(broken + ":1:"), std::string::npos) << e.status();
}

// A history keeps the interventions as they happened.
TEST(ScheduleIoTest, AHistoryKeepsItsInterventions) {
  auto s = deploy::LoadSimSetup(Scenario("schedule_hist.textproto",
                                         "intervention { at_s: 9 robots: \"4-5\" link { delay: \"exp:3\" } }\n"),
                                {});
  ASSERT_TRUE(s.ok()) << s.status();
  deploy::HistoryRun run;
  run.history.modules = 12;
  run.history.interventions.push_back({9.5, 0, s->agent.interventions[0]});
  const std::string path = TempDir() + "/schedule_history.pb";
  ASSERT_TRUE(deploy::WriteHistoryFile(path, s->ruleset_proto, {run}).ok());
  auto h = deploy::LoadHistoryFile(path);
  ASSERT_TRUE(h.ok()) << h.status();
  ASSERT_EQ(h->runs.at(0).history.interventions.size(), 1u);
  const flotilla::world::AppliedIntervention& x = h->runs[0].history.interventions[0];
  EXPECT_DOUBLE_EQ(x.t, 9.5);
  EXPECT_EQ(x.what.Describe(), "link of robots 4-5: delay exp:3, loss 0.1");
}

// In process, a kill is refused (the process swarm's); link changes run.
TEST(ScheduleIoTest, TheAgentLevelInProcessTakesLinkChangesOnly) {
  const std::string kill = Scenario("schedule_sim_kill.textproto",
                                    "level: \"agents\"\nintervention { at_s: 9 robots: \"4\" kill: true }\n");
  Result r = Flotilla("sim " + kill + " --runs 1 --steps 100");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("that is the process swarm's (flotilla run)"), std::string::npos) << r.err;
  const std::string micro = Scenario("schedule_sim_micro.textproto",
                                     "intervention { at_s: 9 link { delay: \"const:2\" } }\n");
  r = Flotilla("sim " + micro + " --runs 1 --steps 100");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("the microscopic model has neither"), std::string::npos) << r.err;
  r = Flotilla("sim " + micro + " --level agents --runs 2 --steps 2000");
  EXPECT_EQ(r.code, 0) << r.err;
}

// flotilla ctl refuses what cannot hold before it joins any domain, and
// says when nobody answers (a run folder whose run is not going).
TEST(ScheduleIoTest, FlotillaCtlRefusesBadInputAndSaysWhenNoWorldAnswers) {
  Result r = Flotilla("ctl " + TempDir() + "/no_run_here pause");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("not a run folder (no plan.textproto)"), std::string::npos) << r.err;
  auto s = deploy::LoadSimSetup(Scenario("ctl_plan.textproto", ""), {});
  ASSERT_TRUE(s.ok()) << s.status();
  const std::string dir = TempDir() + "/ctl_run";
  std::filesystem::create_directories(dir);
  std::string text;
  ASSERT_TRUE(google::protobuf::TextFormat::PrintToString(deploy::MakeRunPlan(*s, 41, 0, dir), &text));
  Write("ctl_run/plan.textproto", text);
  r = Flotilla("ctl " + dir + " kill --robots 12");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("robot 12 is not in the swarm"), std::string::npos) << r.err;
  r = Flotilla("ctl " + dir + " kill");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("a kill names its robots"), std::string::npos) << r.err;
  r = Flotilla("ctl " + dir + " link --robots 1");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("say what changes"), std::string::npos) << r.err;
  r = Flotilla("ctl " + dir + " pause");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("control.key"), std::string::npos) << "no key, no control: " << r.err;
  Write("ctl_run/control.key", std::string(64, 'a') + "\n");
  r = Flotilla("ctl " + dir + " pause --wait 1");
  EXPECT_NE(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("no world of run 41 answers (has the run ended?)"), std::string::npos) << r.err;
}

}  // namespace
