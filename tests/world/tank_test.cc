// The Bullet tank: drag against its analytic solution, the wall, the plane,
// latching face to face (and not corner to corner), release, determinism,
// and the agent level running in it.
#include "world/tank.h"

#include <gtest/gtest.h>

#include <cmath>

#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"
#include "world/agent_world.h"
#include "world/globe_track.h"
#include "world/history.h"
#include "world/hydrodynamics.h"
#include "world/yield_stats.h"

namespace flotilla::world {
namespace {

std::shared_ptr<const FlowField> Uniform(double vx, double vy, double half = 0.6) {
  FlowField f = FlowField::Still(half, 50);
  for (int j = 0; j < 50; ++j) {
    for (int i = 0; i < 50; ++i) f.cell(i, j) = {vx, vy};
  }
  return std::make_shared<const FlowField>(std::move(f));
}

// A shear: water moving north east of x = 0 and south west of it. It drags
// a pair that straddles x = 0 apart, and turns it.
std::shared_ptr<const FlowField> Shear(double speed) {
  FlowField f = FlowField::Still(0.6, 50);
  for (int j = 0; j < 50; ++j) {
    for (int i = 0; i < 50; ++i) f.cell(i, j) = {0, f.CellCentre(i, j).x > 0 ? speed : -speed};
  }
  return std::make_shared<const FlowField>(std::move(f));
}

TankModel Quiet() {
  TankModel m;
  m.noise_sigma_n = 0;
  return m;
}

double Dist(const Tank& t, int a, int b) {
  return std::hypot(t.pose(a).x_m - t.pose(b).x_m, t.pose(a).y_m - t.pose(b).y_m);
}

// One step, every latch it proposes opened where the table allows (no
// controllers: latches stay).
void StepOpeningLatches(Tank& tank, LatchTable& table, std::vector<Touch>& touches) {
  touches.clear();
  tank.Step(table, touches);
  for (const Touch& t : touches) {
    if (table.CanOpen(t.a, t.sa, t.b, t.sb)) tank.OnOpened(*table.Find(table.Open(t.a, t.sa, t.b, t.sb)));
  }
}

TEST(FlowFieldTest, BilinearBetweenCellCentres) {
  FlowField f = FlowField::Still(1.0, 2);  // centres at -0.5 and 0.5
  f.cell(0, 0) = {0, 0};
  f.cell(1, 0) = {1, 0};
  f.cell(0, 1) = {0, 2};
  f.cell(1, 1) = {1, 2};
  EXPECT_DOUBLE_EQ(f.At(0, 0).x, 0.5);
  EXPECT_DOUBLE_EQ(f.At(0, 0).y, 1.0);
  EXPECT_DOUBLE_EQ(f.At(0.25, -0.5).x, 0.75);
  EXPECT_DOUBLE_EQ(f.At(-0.9, 0.9).x, 0.0);  // beyond the centres: the edge cell
  EXPECT_DOUBLE_EQ(f.At(-0.9, 0.9).y, 2.0);
}

TEST(FlowFieldTest, SyntheticPumpsStirWithTheMeanSpeedAsked) {
  PumpModel p;
  const FlowField f = SyntheticFlow(p, 0.6);
  EXPECT_NEAR(f.MeanSpeed(0.6), p.mean_speed_ms, 1e-9);
  // Still outside the tank; no flow out through the wall.
  EXPECT_EQ(f.cell(0, 0).x, 0);
  for (int k = 0; k < 64; ++k) {
    const double a = 2 * M_PI * k / 64;
    const Vec2 v = f.At(0.595 * std::cos(a), 0.595 * std::sin(a));
    EXPECT_LT(v.x * std::cos(a) + v.y * std::sin(a), 0.02) << "at angle " << a;
  }
}

TEST(HydrodynamicsTest, FaceSquareToTheFlowTakesEquationOneInFull) {
  const TankModel m = Quiet();
  const auto flow = Uniform(0.2, 0);
  PlanarState s;
  const PlanarWrench w = FaceDrag(m, *flow, s);
  const double expected = 0.5 * 1000 * 0.7 * (m.side_m * m.depth_m) * 0.2 * 0.2;
  EXPECT_NEAR(w.f.x, expected, 1e-12);
  EXPECT_NEAR(w.f.y, 0, 1e-12);
  EXPECT_NEAR(w.torque, 0, 1e-12);
  // At 45 degrees two faces meet the water: sqrt(2) times the area.
  s.yaw = M_PI / 4;
  EXPECT_NEAR(FaceDrag(m, *flow, s).f.x, std::sqrt(2.0) * expected, 1e-12);
  // A latched (dry) face takes nothing.
  s.yaw = 0;
  EXPECT_NEAR(FaceDrag(m, *flow, s, 0xF & ~(1u << 2)).f.x, 0, 1e-12);
  // A spinning body in still water is slowed.
  PlanarState spin;
  spin.w = 3;
  EXPECT_LT(FaceDrag(m, *Uniform(0, 0), spin).torque, 0);
}

TEST(HydrodynamicsTest, AFlowThatDiffersAcrossTheBodyTurnsIt) {
  // Faster water on the north side pushes the east... the west face's
  // northern half harder: a clockwise torque.
  FlowField f = FlowField::Still(0.6, 50);
  for (int j = 0; j < 50; ++j) {
    for (int i = 0; i < 50; ++i) f.cell(i, j) = {0.1 + 2 * std::max(0.0, f.CellCentre(i, j).y), 0};
  }
  PlanarState s;
  EXPECT_LT(FaceDrag(Quiet(), f, s).torque, 0);
}

// m dv/dt = k (U - v)^2 with k = rho C A / 2: v(t) = U (t / tau) / (1 + t / tau),
// tau = m / (k U). At t = tau the body moves at half the flow's speed.
TEST(TankTest, ABodyApproachesAUniformFlowAsTheDragLawPredicts) {
  for (double step : {1.0 / 240, 1.0 / 60}) {
    TankModel m = Quiet();
    m.step_s = step;
    const double U = 0.2;
    Tank tank(m, Uniform(U, 0), 1, Rng(1));
    tank.TEST_Place(0, {-0.4, 0, 0});
    const double k = 0.5 * m.water_density_kgm3 * m.drag_coefficient * m.side_m * m.depth_m;
    const double tau = m.mass_kg / (k * U);
    LatchTable table(synth::testing::Named("chain6"), 1);
    std::vector<Touch> touches;
    for (double t_check : {tau, 3 * tau}) {
      while (tank.time() < t_check - 1e-9) tank.Step(table, touches);
      const double want = U * (tank.time() / tau) / (1 + tank.time() / tau);
      EXPECT_NEAR(tank.velocity(0).x, want, 0.03 * want) << "step " << step << " at t = " << tank.time();
      EXPECT_NEAR(tank.velocity(0).y, 0, 1e-6);
      EXPECT_NEAR(tank.spin(0), 0, 1e-6);
    }
  }
}

TEST(TankTest, BodiesStayInTheTankAndInThePlane) {
  TankModel m;
  m.noise_sigma_n = 0.1;  // twice the paper's, in water twice as fast: a rough ride
  PumpModel p;
  p.mean_speed_ms = 0.3;
  Tank tank(m, std::make_shared<const FlowField>(SyntheticFlow(p, m.tank_radius_m)), 60, Rng(3));
  tank.TEST_SetLatching(false);
  LatchTable table(synth::testing::Named("chain6"), 60);
  std::vector<Touch> touches;
  double max_r = 0, off_plane = 0;
  for (int s = 0; s < 60 * 120; ++s) {
    tank.Step(table, touches);
    for (int i = 0; i < tank.modules(); ++i) {
      max_r = std::max(max_r, std::hypot(tank.pose(i).x_m, tank.pose(i).y_m));
      off_plane = std::max(off_plane, tank.OffPlane(i));
    }
  }
  EXPECT_EQ(off_plane, 0.0);
  // Pressed by the flow, a module may sink a few millimetres into the wall
  // (Bullet's penetration), but its centre stays well inside.
  EXPECT_LT(max_r, m.tank_radius_m - m.side_m / 4);
  EXPECT_GT(max_r, m.tank_radius_m - 0.1) << "the flow should carry some to the wall";
  EXPECT_EQ(tank.stats().wall_escapes, 0u);
  EXPECT_EQ(tank.stats().numerical_resets, 0u);
}

// Two modules pushed together, slot 1 of one against slot 3 of the other.
struct Pair {
  TankModel m = Quiet();
  std::unique_ptr<Tank> tank;
  LatchTable table{synth::testing::Named("chain6"), 2};
  std::vector<Touch> touches;

  explicit Pair(std::shared_ptr<const FlowField> flow, double yaw0 = 0, double yaw1 = 0, double friction = 0.2) {
    m.friction = friction;
    tank = std::make_unique<Tank>(m, std::move(flow), 2, Rng(5));
    // 3 mm apart (a corner first: further), closing at 16 cm/s.
    const double gap = 0.0175 + (std::abs(std::remainder(yaw0, M_PI / 2)) > 0.1 ? 0.008 : 0.0015);
    tank->TEST_Place(0, {-gap, 0, yaw0}, {0.08, 0});
    tank->TEST_Place(1, {gap, 0, yaw1}, {-0.08, 0});
  }
  // Steps until a touch is proposed (opening it as the world would), or `seconds`.
  std::optional<uint64_t> RunUntilTouch(double seconds) {
    const double end = tank->time() + seconds;
    while (tank->time() < end) {
      touches.clear();
      tank->Step(table, touches);
      if (!touches.empty()) {
        const Touch& t = touches.front();
        const uint64_t id = table.Open(t.a, t.sa, t.b, t.sb);
        tank->OnOpened(*table.Find(id));
        return id;
      }
    }
    return std::nullopt;
  }
  void Run(double seconds) {
    const double end = tank->time() + seconds;
    while (tank->time() < end) {
      touches.clear();
      tank->Step(table, touches);
      ASSERT_TRUE(touches.empty()) << "no new contact expected";
    }
  }
};

TEST(TankTest, ModulesPushedFaceToFaceLatchAndHoldWhileTheFlowPullsThemApart) {
  Pair p(Uniform(0, 0));
  auto id = p.RunUntilTouch(1.0);
  ASSERT_TRUE(id.has_value());
  const LatchTable::Latch& L = *p.table.Find(*id);
  EXPECT_EQ(L.a, 0);
  EXPECT_EQ(L.sa, 1);
  EXPECT_EQ(L.b, 1);
  EXPECT_EQ(L.sb, 3);
  EXPECT_TRUE(p.tank->latched(0, 1));
  // Now the water drags them apart, and turns them, at 30 cm/s either way.
  Pair q(Shear(0.3));
  ASSERT_TRUE(q.RunUntilTouch(1.0).has_value());
  double worst = 0, worst_turn = 0;
  for (int s = 0; s < 600; ++s) {
    q.Run(q.m.step_s);
    worst = std::max(worst, std::abs(Dist(*q.tank, 0, 1) - q.m.side_m));
    worst_turn = std::max(worst_turn, std::abs(std::remainder(q.tank->pose(1).yaw_rad - q.tank->pose(0).yaw_rad, 2 * M_PI)));
  }
  EXPECT_LT(worst, 0.001) << "centres within 1 mm of a side apart";
  EXPECT_LT(worst_turn, 2 * M_PI / 180) << "faces within 2 degrees of square";
}

TEST(ConnectorsTest, FaceToFaceOnlyWithinTheCaptureDistanceAndAngle) {
  const TankModel m;
  const double s = m.side_m;
  // Slot 1 (east) of a against slot 3 (west) of b.
  auto f = FaceToFace(m, {0, 0, 0}, {s + 0.002, 0, 0});
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->slot_a, 1);
  EXPECT_EQ(f->slot_b, 3);
  // b turned a quarter turn: its slot 2 now faces west... no, slot 4 faces
  // west when b's yaw is pi/2 (slot 1 north, 2 west).
  f = FaceToFace(m, {0, 0, 0}, {s, 0, M_PI / 2});
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->slot_b, 2);
  // Too far apart, too skew, offset along the face, corner to corner.
  EXPECT_FALSE(FaceToFace(m, {0, 0, 0}, {s + 1.5 * m.capture_distance_m, 0, 0}).has_value());
  EXPECT_FALSE(FaceToFace(m, {0, 0, 0}, {s + 0.002, 0, 1.5 * m.capture_angle_rad}).has_value());
  EXPECT_FALSE(FaceToFace(m, {0, 0, 0}, {s, 0.6 * s, 0}).has_value());
  EXPECT_FALSE(FaceToFace(m, {0, 0, M_PI / 4}, {s * std::sqrt(2.0) + 0.001, 0, M_PI / 4}).has_value());
}

TEST(TankTest, ModulesMeetingCornerToCornerBounceWithoutLatching) {
  // Frictionless, so that the corners' impact does not spin them round
  // into a face-to-face contact (that would be a second, legitimate meeting).
  Pair p(Uniform(0, 0), M_PI / 4, M_PI / 4, /*friction=*/0);
  double closest = 1;
  for (int s = 0; s < 24; ++s) {
    EXPECT_FALSE(p.RunUntilTouch(p.m.step_s).has_value()) << "at t = " << p.tank->time();
    closest = std::min(closest, Dist(*p.tank, 0, 1));
  }
  EXPECT_LT(closest, p.m.side_m * std::sqrt(2.0) + 0.001) << "the corners met";
  EXPECT_LT(p.tank->velocity(0).x, 0) << "and bounced";
}

TEST(TankTest, AReleasedLatchSeparatesAndRestsItsConnectors) {
  Pair p(Shear(0.2));
  auto id = p.RunUntilTouch(1.0);
  ASSERT_TRUE(id.has_value());
  p.Run(2.0);
  EXPECT_NEAR(Dist(*p.tank, 0, 1), p.m.side_m, 0.001);
  auto L = p.table.Release(*id);
  ASSERT_TRUE(L.has_value());
  p.tank->OnReleased(*L);
  EXPECT_FALSE(p.tank->latched(0, 1));
  p.Run(1.0);  // within the refractory time: no new contact
  EXPECT_GT(Dist(*p.tank, 0, 1), p.m.side_m + 0.05);
}

TEST(TankTest, TheSameSeedGivesTheSameTrajectory) {
  const TankModel m;
  const auto flow = std::make_shared<const FlowField>(SyntheticFlow(PumpModel{}, m.tank_radius_m));
  auto run = [&](uint64_t seed) {
    Tank tank(m, flow, 24, Rng(seed));
    LatchTable table(synth::testing::Named("chain6"), 24);
    std::vector<Touch> touches;
    std::vector<double> out;
    for (int s = 0; s < 1200; ++s) {
      StepOpeningLatches(tank, table, touches);
    }
    for (int i = 0; i < 24; ++i) out.insert(out.end(), {tank.pose(i).x_m, tank.pose(i).y_m, tank.pose(i).yaw_rad});
    return out;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
}

// A step's per-body work shared out over threads changes nothing: the same
// seed gives the same poses and latches, bit for bit, on 1, 2 or 3 threads,
// in a tank crowded enough that the threads share out pairs and bodies.
TEST(TankTest, ThreadsDoNotChangeATrajectory) {
  TankModel m;
  m.tank_radius_m = 0.6 * std::sqrt(400 / 24.0);
  m.wall_segments = 290;
  const auto flow = std::make_shared<const FlowField>(SyntheticFlow(PumpModel{}, m.tank_radius_m));
  const synth::Target chain = synth::testing::Named("chain6");
  auto run = [&](int threads) {
    Tank tank(m, flow, 400, Rng(11), 0, threads);
    LatchTable table(chain, 400);
    std::vector<Touch> touches;
    for (int s = 0; s < 600; ++s) {
      StepOpeningLatches(tank, table, touches);
    }
    std::vector<double> out;
    for (int i = 0; i < tank.modules(); ++i) {
      out.insert(out.end(), {tank.pose(i).x_m, tank.pose(i).y_m, tank.pose(i).yaw_rad, tank.velocity(i).x, tank.spin(i)});
    }
    out.push_back(static_cast<double>(tank.stats().touches));
    return out;
  };
  const std::vector<double> one = run(1);
  EXPECT_GT(one.back(), 10) << "the test wants latches made";
  EXPECT_EQ(run(2), one);
  EXPECT_EQ(run(3), one);
}

// The tank's two shortcuts past Bullet's defaults (slack ahead of a moving
// box in the broadphase, which decides only which pairs the narrowphase
// looks at; no gyroscopic solve for bodies that turn about z alone) must not
// change the physics: modules' speeds and places in the tank, with latching,
// agree by KS with the tank on Bullet's defaults (as it was before), over
// runs of several seeds. The runs diverge (other rounding), so agreement is
// in law, not in trajectories.
TEST(TankTest, TheTanksShortcutsLeaveThePhysicsAsItWas) {
  const TankModel m;
  const auto flow = std::make_shared<const FlowField>(SyntheticFlow(PumpModel{}, m.tank_radius_m));
  const synth::Target chain = synth::testing::Named("chain6");
  struct Samples {
    std::vector<double> speed, radius;
    uint64_t touches = 0;
    double closest = 1;  // m, centre to centre, at the closest
  };
  auto run = [&](bool bullet_defaults) {
    Samples out;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      Tank tank(m, flow, 24, Rng(seed));
      if (bullet_defaults) tank.TEST_UseBulletDefaults();
      LatchTable table(chain, 24);
      std::vector<Touch> touches;
      for (int s = 1; s <= static_cast<int>(240 / m.step_s); ++s) {
        StepOpeningLatches(tank, table, touches);
        for (int i = 0; i < 24 && s % 6 == 0; ++i) {  // ten times a second: an impact lasts longer
          for (int j = i + 1; j < 24; ++j) out.closest = std::min(out.closest, Dist(tank, i, j));
        }
        if (s % 300 != 0 || tank.time() < 20) continue;  // every 5 s after the first 20
        for (int i = 0; i < 24; ++i) {
          out.speed.push_back(std::hypot(tank.velocity(i).x, tank.velocity(i).y));
          out.radius.push_back(std::hypot(tank.pose(i).x_m, tank.pose(i).y_m));
        }
      }
      out.touches += tank.stats().touches;
    }
    return out;
  };
  const Samples before = run(true), now = run(false);
  ASSERT_EQ(before.speed.size(), now.speed.size());
  EXPECT_GT(KolmogorovSmirnov(before.speed, now.speed).p_value, 1e-3);
  EXPECT_GT(KolmogorovSmirnov(before.radius, now.radius).p_value, 1e-3);
  EXPECT_GT(before.touches, 20u);
  EXPECT_NEAR(static_cast<double>(now.touches), static_cast<double>(before.touches), 0.5 * before.touches);
  // A pair the broadphase missed would let two modules pass through each
  // other. Impacts sink a module a few millimetres into another (about
  // 30 mm between centres at the closest, for a 35 mm side), never through.
  EXPECT_GT(now.closest, 0.75 * m.side_m);
  EXPECT_GT(before.closest, 0.75 * m.side_m);
}

// The agent level in the tank: robots meet where the water brings them, and
// what they did is a valid sequence of grammar steps.
TEST(TankTest, TheAgentLevelAssemblesInTheTankAndItsHistoryChecks) {
  const synth::Target t = synth::testing::Named("chain6");
  auto s = synth::Synthesize(t, synth::SynthOptions{});
  ASSERT_TRUE(s.ok());
  AgentOptions a;
  a.world = WorldKind::kTank;
  a.tank.flow = std::make_shared<const FlowField>(SyntheticFlow(PumpModel{}, a.tank.model.tank_radius_m));
  a.steps = static_cast<uint64_t>(600 / a.tank.model.step_s);  // ten simulated minutes
  a.sample_every = a.steps / 10;
  a.record_history = true;
  const AgentRunResult r = RunAgents(s->ruleset, t, a, 1, 0);
  EXPECT_GT(r.run.counters.links, 5u);
  EXPECT_EQ(r.faults.wrong_structures, 0u);
  EXPECT_EQ(r.faults.numerical_resets, 0u);
  EXPECT_NEAR(r.end_time_s, 600, 1);
  const CheckReport rep = CheckHistory(r.history, s->ruleset, 10.0);
  EXPECT_TRUE(rep.ok()) << (rep.problems.empty() ? "" : rep.problems.front());
  EXPECT_GT(rep.applications, 5u);
  const AgentRunResult again = RunAgents(s->ruleset, t, a, 1, 0);
  EXPECT_EQ(again.run.yield, r.run.yield);
  EXPECT_EQ(again.run.counters.links, r.run.counters.links);
  // The tank's step on two threads: the same run, event for event.
  a.tank.threads = 2;
  const AgentRunResult two = RunAgents(s->ruleset, t, a, 1, 0);
  EXPECT_EQ(two.run.yield, r.run.yield);
  EXPECT_EQ(two.sample_time_s, r.sample_time_s);
  ASSERT_EQ(two.history.applications.size(), r.history.applications.size());
  for (size_t i = 0; i < r.history.applications.size(); ++i) {
    EXPECT_EQ(two.history.applications[i].t_c, r.history.applications[i].t_c) << "application " << i;
    EXPECT_EQ(two.history.applications[i].robot_c, r.history.applications[i].robot_c) << "application " << i;
  }
}

}  // namespace
}  // namespace flotilla::world

namespace flotilla::world {
namespace {

// Eq. 2 undoes Eq. 1: a globe carried by a known field without noise gives
// back that field where it went.
TEST(GlobeTrackTest, EquationTwoRecoversTheFieldTheGlobeWasCarriedBy) {
  const FlowField truth = SyntheticFlow(PumpModel{}, 0.6);
  GlobeModel g;
  std::vector<TrackPoint> track;
  for (int k = 0; k < 3; ++k) {
    auto t = SimulateGlobe(truth, g, 0.6, 300, 0.05, 0, Rng(9, k), k, 1.0 / 1000);
    track.insert(track.end(), t.begin(), t.end());
  }
  TrackFieldReport rep;
  const FlowField got = FlowFromTrack(track, g, 0.6, 50, &rep);
  EXPECT_GT(rep.cells_observed, 100);
  double err = 0, speed = 0;
  int n = 0;
  for (const TrackPoint& p : track) {
    const Vec2 a = truth.At(p.x_m, p.y_m), b = got.At(p.x_m, p.y_m);
    err += std::hypot(a.x - b.x, a.y - b.y);
    speed += std::hypot(a.x, a.y);
    ++n;
  }
  EXPECT_LT(err / n, 0.15 * speed / n) << "mean error against mean speed along the track";
  const StepStats st = Steps(track);
  EXPECT_EQ(st.lengths.size(), track.size() - 3);
}

}  // namespace
}  // namespace flotilla::world
