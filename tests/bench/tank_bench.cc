// The tank's speed: simulated seconds per wall second for 24, 200, 1,000
// and 10,000 modules on one thread and on every core, each beside a bare
// Bullet loop of the same bodies (same shapes, margins, wall and step, a
// random push instead of the water) on as many threads, run in the same
// process; then where a tank step's time goes. Prints figures; asserts
// nothing.
//
//   build/default/tests/bench/tank_bench [--quick]
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <thread>
#include <vector>

#include "synth/random_tree.h"
#include "synth/synthesis.h"
#include "world/agent_world.h"
#include "world/hydrodynamics.h"
#include "world/parallel_bullet.h"
#include "world/tank.h"

namespace {
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
using namespace flotilla;
using namespace flotilla::world;

// Bullet alone: the tank's bodies, wall and settings (centimetre units,
// GJK box-box, 2.5 mm margins), each body pushed by a force that wanders.
double BareBullet(const TankModel& m, const std::vector<Pose>& at, double seconds, int threads) {
  WorkerPool pool(threads);
  btDefaultCollisionConfiguration config;
  ParallelDispatcher dispatcher(&config, pool);
  dispatcher.registerCollisionCreateFunc(BOX_SHAPE_PROXYTYPE, BOX_SHAPE_PROXYTYPE,
                                         config.getCollisionAlgorithmCreateFunc(CONVEX_HULL_SHAPE_PROXYTYPE,
                                                                                CONVEX_HULL_SHAPE_PROXYTYPE));
  btDbvtBroadphase broadphase;
  broadphase.m_prediction = 0.5f;  // the tank's slack ahead of a moving box
  btSequentialImpulseConstraintSolver solver;
  ParallelWorld world(&dispatcher, &broadphase, &solver, &config, pool);
  world.setGravity(btVector3(0, 0, 0));
  const float L = 100;
  btBoxShape box(btVector3(static_cast<float>(m.side_m / 2 * L), static_cast<float>(m.side_m / 2 * L),
                           static_cast<float>(m.depth_m / 2 * L)));
  box.setMargin(0.25f);
  const double R = m.tank_radius_m * L;
  const double seg = 2 * M_PI * R / m.wall_segments * 1.1;
  btBoxShape wall(btVector3(1, static_cast<float>(seg / 2), static_cast<float>(m.depth_m * L)));
  wall.setMargin(0.25f);
  std::vector<std::unique_ptr<btRigidBody>> walls, bodies;
  for (int k = 0; k < m.wall_segments; ++k) {
    const double a = 2 * M_PI * k / m.wall_segments;
    btTransform t;
    t.setIdentity();
    t.setOrigin(btVector3(static_cast<float>((R + 1) * std::cos(a)), static_cast<float>((R + 1) * std::sin(a)), 0));
    t.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<float>(a)));
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, &wall);
    info.m_startWorldTransform = t;
    walls.push_back(std::make_unique<btRigidBody>(info));
    world.addRigidBody(walls.back().get());
  }
  const float inertia = static_cast<float>(m.Inertia() * L * L);
  for (const Pose& p : at) {
    btTransform t;
    t.setIdentity();
    t.setOrigin(btVector3(static_cast<float>(p.x_m * L), static_cast<float>(p.y_m * L), 0));
    t.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<float>(p.yaw_rad)));
    btRigidBody::btRigidBodyConstructionInfo info(static_cast<float>(m.mass_kg), nullptr, &box,
                                                  btVector3(inertia, inertia, inertia));
    info.m_startWorldTransform = t;
    info.m_linearDamping = 0.6f;
    bodies.push_back(std::make_unique<btRigidBody>(info));
    bodies.back()->setLinearFactor(btVector3(1, 1, 0));
    bodies.back()->setAngularFactor(btVector3(0, 0, 1));
    bodies.back()->setActivationState(DISABLE_DEACTIVATION);
    world.addRigidBody(bodies.back().get());
  }
  Rng rng(1);
  std::vector<double> heading(at.size());
  for (double& h : heading) h = 2 * M_PI * rng.Uniform();
  const int steps = static_cast<int>(seconds / m.step_s);
  const auto t0 = Clock::now();
  for (int s = 0; s < steps; ++s) {
    for (size_t i = 0; i < bodies.size(); ++i) {
      heading[i] += 0.2 * (rng.Uniform() - 0.5);
      bodies[i]->applyCentralForce(btVector3(static_cast<float>(2 * std::cos(heading[i])),
                                             static_cast<float>(2 * std::sin(heading[i])), 0));
    }
    world.stepSimulation(static_cast<float>(m.step_s), 0);
  }
  const double wall_s = Since(t0);
  for (auto& b : bodies) world.removeRigidBody(b.get());
  for (auto& w : walls) world.removeRigidBody(w.get());
  return steps * m.step_s / wall_s;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const synth::Target chain = synth::LatticeTree({{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 0}}, "chain6").value();
  const synth::Ruleset rs = synth::Synthesize(chain, synth::SynthOptions{})->ruleset;
  // The paper's tank holds 24 modules; larger swarms get a larger tank at
  // the same density (2.6 % of the water covered), pumps scaled with it.
  auto tank_for = [](int n) {
    TankModel m;
    m.tank_radius_m *= std::sqrt(n / 24.0);
    m.wall_segments = static_cast<int>(72 * std::sqrt(n / 24.0));
    return m;
  };
  auto flow_for = [](const TankModel& m) {
    PumpModel p;
    const double k = m.tank_radius_m / 0.6;
    p.jet_length_m *= k;
    p.jet_width_m *= k;
    p.pumps = static_cast<int>(4 * k);
    return std::make_shared<const FlowField>(SyntheticFlow(p, m.tank_radius_m));
  };
  const double step_s = TankModel{}.step_s;

  const int cores = std::max(1u, std::thread::hardware_concurrency());
  std::printf("1. real-time factor (simulated s per wall s), step %.4f s, on 1 thread and on %d; the tank\n"
              "   grows with the swarm from the paper's 0.6 m radius for 24 (same density); the agent level\n"
              "   (controllers, latches, links) on 1 thread\n", step_s, cores);
  std::printf("   %6s %9s %9s %11s %11s %9s %10s %10s\n", "bodies", "tank 1", "bare 1", "tank all", "bare all",
              "agents", "tank/bare", "all/1");
  for (int n : {24, 200, 1000, 10000}) {
    const TankModel m = tank_for(n);
    const auto flow = flow_for(m);
    const double seconds = n >= 10000 ? (quick ? 2 : 8) : n > 200 ? (quick ? 5 : 20) : (quick ? 30 : 120);
    // The tank alone, latching as it would (a latch table, no controllers).
    auto tank_rtf = [&](int threads, std::vector<Pose>* start) {
      Tank tank(m, flow, n, Rng(1), 0, threads);
      if (start) {
        for (int i = 0; i < n; ++i) start->push_back(tank.pose(i));
      }
      LatchTable table(chain, n);
      std::vector<Touch> touches;
      const int steps = static_cast<int>(seconds / m.step_s);
      const auto t0 = Clock::now();
      for (int s = 0; s < steps; ++s) {
        touches.clear();
        tank.Step(table, touches);
      }
      return steps * m.step_s / Since(t0);
    };
    std::vector<Pose> start;
    const double tank1 = tank_rtf(1, &start), bare1 = BareBullet(m, start, seconds, 1);
    const double tank_all = tank_rtf(cores, nullptr), bare_all = BareBullet(m, start, seconds, cores);
    // The whole agent level in the tank, where it is quick enough to time.
    double agent_rtf = 0;
    if (n <= 1000) {
      AgentOptions a;
      a.modules = n;
      a.world = WorldKind::kTank;
      a.tank = {m, flow};
      a.steps = static_cast<uint64_t>(seconds / m.step_s);
      a.sample_every = a.steps;
      const auto t0 = Clock::now();
      const AgentRunResult r = RunAgents(rs, chain, a, 1, 0);
      agent_rtf = r.end_time_s / Since(t0);
    }
    char agents[32] = "-";
    if (agent_rtf > 0) std::snprintf(agents, sizeof agents, "%.1fx", agent_rtf);
    std::printf("   %6d %8.1fx %8.1fx %10.1fx %10.1fx %9s %10.2f %10.2f\n", n, tank1, bare1, tank_all, bare_all, agents,
                tank1 / bare1, tank_all / tank1);
  }

  std::printf("2. where a tank step's time goes (1,000 modules; shares of one step)\n");
  {
    const int n = 1000;
    const TankModel m = tank_for(n);
    const auto flow = flow_for(m);
    const int steps = quick ? 120 : 600;
    Tank tank(m, flow, n, Rng(2));
    LatchTable table(chain, n);
    std::vector<Touch> touches;
    auto t0 = Clock::now();
    for (int s = 0; s < steps; ++s) {
      touches.clear();
      tank.Step(table, touches);
    }
    const double whole = Since(t0) / steps;
    tank.TEST_SetLatching(false);
    t0 = Clock::now();
    for (int s = 0; s < steps; ++s) tank.Step(table, touches);
    const double no_touch = Since(t0) / steps;
    // The drag alone, for the same bodies.
    t0 = Clock::now();
    double sink = 0;
    for (int s = 0; s < steps; ++s) {
      for (int i = 0; i < n; ++i) {
        PlanarState st;
        const Pose p = tank.pose(i);
        st.p = {p.x_m, p.y_m};
        st.yaw = p.yaw_rad;
        st.v = tank.velocity(i);
        st.w = tank.spin(i);
        sink += FaceDrag(m, *flow, st).f.x;
      }
    }
    const double drag = Since(t0) / steps;
    std::printf("   step %.0f us: drag over %d sections %.0f %%, finding face-to-face connectors %.0f %%, "
                "Bullet (collide, solve, integrate) %.0f %%%s\n",
                whole * 1e6, 4 * m.sections_per_face * n, 100 * drag / whole, 100 * (whole - no_touch) / whole,
                100 * (no_touch - drag) / whole, sink == 12345 ? " " : "");
  }
  return 0;
}
