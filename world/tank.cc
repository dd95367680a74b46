#include "world/tank.h"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "world/connectors.h"
#include "world/hydrodynamics.h"
#include "world/parallel_bullet.h"
#include "world/worker_pool.h"

namespace flotilla::world {

namespace {

// Bullet's tolerances (collision margin 0.04, contact breaking 0.02) are
// tuned for bodies near a unit across; a 3.5 cm module in metres is far
// below that. Inside Bullet a length unit is therefore a centimetre.
constexpr double kL = 100;  // Bullet units per metre
constexpr double kMarginM = 0.0025;
constexpr double kBroadphasePrediction = 0.5;
// The fewest bodies worth a thread's wake-up in a per-body loop.
constexpr int kBodiesPerRange = 64;

btVector3 ToBt(double x, double y) { return btVector3(static_cast<btScalar>(x * kL), static_cast<btScalar>(y * kL), 0); }

double YawOf(const btTransform& t) {
  btScalar yaw, pitch, roll;
  t.getBasis().getEulerZYX(yaw, pitch, roll);
  return yaw;
}

}  // namespace

struct Tank::Bullet {
  explicit Bullet(int threads) : pool(threads) {}
  WorkerPool pool;
  btDefaultCollisionConfiguration config;
  ParallelDispatcher dispatcher{&config, pool};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  ParallelWorld world{&dispatcher, &broadphase, &solver, &config, pool};
  std::unique_ptr<btBoxShape> module_shape, wall_shape;
  std::vector<std::unique_ptr<btRigidBody>> bodies, walls;
  std::unordered_map<uint64_t, std::unique_ptr<btFixedConstraint>> latches;  // by latch id

  ~Bullet() {
    for (auto& [id, c] : latches) world.removeConstraint(c.get());
    for (auto& b : bodies) world.removeRigidBody(b.get());
    for (auto& w : walls) world.removeRigidBody(w.get());
  }
};

Tank::Tank(const TankModel& model, std::shared_ptr<const FlowField> flow, int modules, Rng rng, double start_s,
           int threads)
    : m_(model), n_(modules), flow_(std::move(flow)), rng_(rng), t_(start_s), bt_(std::make_unique<Bullet>(threads)),
      noise_(modules), latch_at_(static_cast<size_t>(modules) * 4, 0), off_until_(static_cast<size_t>(modules) * 4, -1) {
  Bullet& b = *bt_;
  // Box against box by GJK, which honours the margins below, instead of
  // Bullet's box-box detector, which makes contacts only once boxes overlap.
  b.dispatcher.registerCollisionCreateFunc(BOX_SHAPE_PROXYTYPE, BOX_SHAPE_PROXYTYPE,
                                           b.config.getCollisionAlgorithmCreateFunc(CONVEX_HULL_SHAPE_PROXYTYPE,
                                                                                    CONVEX_HULL_SHAPE_PROXYTYPE));
  b.world.setGravity(btVector3(0, 0, 0));
  // A module moves a few millimetres a step, past the broadphase's 0.5 mm
  // of slack around its box, so that every body would leave Bullet's tree
  // and go back in every step (a fifth of a 1,000-module step). Slack of
  // half a box ahead in the direction of motion keeps it in place for
  // several steps; the boxes then overlap a few more pairs, whose contacts
  // the narrowphase finds empty: the same contacts, other rounding.
  b.broadphase.m_prediction = static_cast<btScalar>(kBroadphasePrediction);
  b.world.getSolverInfo().m_numIterations = m_.solver_iterations;
  const double half = m_.side_m / 2 * kL;
  b.module_shape = std::make_unique<btBoxShape>(btVector3(static_cast<btScalar>(half), static_cast<btScalar>(half),
                                                          static_cast<btScalar>(m_.depth_m / 2 * kL)));
  // Bullet makes contact points once bodies are within their margins (plus a
  // little); with its default margin a module closing at 10 cm/s sinks
  // millimetres into another before the first one. A 2.5 mm margin (inside
  // the box: rounded corners) catches contacts a step ahead.
  b.module_shape->setMargin(static_cast<btScalar>(kMarginM * kL));
  // The wall: boxes on a ring, their inner faces on the tank's radius.
  const double R = m_.tank_radius_m * kL;
  const double thick = 2.0;  // cm
  const double seg = 2 * M_PI * R / m_.wall_segments * 1.1;
  b.wall_shape = std::make_unique<btBoxShape>(btVector3(static_cast<btScalar>(thick / 2), static_cast<btScalar>(seg / 2),
                                                        static_cast<btScalar>(m_.depth_m * kL)));
  b.wall_shape->setMargin(static_cast<btScalar>(kMarginM * kL));
  for (int k = 0; k < m_.wall_segments; ++k) {
    const double a = 2 * M_PI * k / m_.wall_segments;
    btTransform t;
    t.setIdentity();
    t.setOrigin(btVector3(static_cast<btScalar>((R + thick / 2) * std::cos(a)),
                          static_cast<btScalar>((R + thick / 2) * std::sin(a)), 0));
    t.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(a)));
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, b.wall_shape.get());
    info.m_startWorldTransform = t;
    info.m_restitution = static_cast<btScalar>(m_.restitution);
    info.m_friction = static_cast<btScalar>(m_.friction);
    b.walls.push_back(std::make_unique<btRigidBody>(info));
    b.world.addRigidBody(b.walls.back().get());
  }
  AddModules(modules);
}

// The modules, placed at random where they do not touch.
void Tank::AddModules(int modules) {
  Bullet& b = *bt_;
  const btScalar mass = static_cast<btScalar>(m_.mass_kg);
  const btScalar inertia = static_cast<btScalar>(m_.Inertia() * kL * kL);
  const double reach = m_.tank_radius_m - m_.side_m;
  // Centres a diagonal and a half apart, so that modules start with room to
  // move; in a crowded tank, once a place is hard to find, a diagonal (and a
  // little): no two bodies overlap, however turned.
  const double roomy = 1.5 * m_.side_m * std::sqrt(2.0), tight = 1.05 * m_.side_m * std::sqrt(2.0);
  std::vector<Vec2> placed;
  for (int i = 0; i < modules; ++i) {
    Vec2 p{};
    for (int attempt = 0; attempt < 20000; ++attempt) {
      const double apart = attempt < 1000 ? roomy : tight;
      p = {(2 * rng_.Uniform() - 1) * reach, (2 * rng_.Uniform() - 1) * reach};
      if (p.x * p.x + p.y * p.y > reach * reach) continue;
      bool clear = true;
      for (const Vec2& q : placed) clear = clear && std::hypot(p.x - q.x, p.y - q.y) > apart;
      if (clear) break;
    }
    placed.push_back(p);
    btTransform t;
    t.setIdentity();
    t.setOrigin(ToBt(p.x, p.y));
    t.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(2 * M_PI * rng_.Uniform())));
    // No motion state: poses are read from the bodies themselves, and
    // Bullet then has no interpolated copy to keep up every step.
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, b.module_shape.get(), btVector3(inertia, inertia, inertia));
    info.m_startWorldTransform = t;
    info.m_restitution = static_cast<btScalar>(m_.restitution);
    info.m_friction = static_cast<btScalar>(m_.friction);
    info.m_linearDamping = 0;
    info.m_angularDamping = 0;
    auto body = std::make_unique<btRigidBody>(info);
    body->setLinearFactor(btVector3(1, 1, 0));
    body->setAngularFactor(btVector3(0, 0, 1));
    body->setActivationState(DISABLE_DEACTIVATION);
    // A module turns about z alone: its gyroscopic torque, w x I w, is zero.
    // Bullet would solve for it anyway, body by body, in the serial solver.
    body->setFlags(body->getFlags() & ~BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY);
    b.world.addRigidBody(body.get());
    b.bodies.push_back(std::move(body));
  }
}

Tank::~Tank() = default;

Pose Tank::pose(int i) const {
  const btTransform& t = bt_->bodies[i]->getCenterOfMassTransform();
  return {t.getOrigin().x() / kL, t.getOrigin().y() / kL, YawOf(t)};
}

Vec2 Tank::velocity(int i) const {
  const btVector3& v = bt_->bodies[i]->getLinearVelocity();
  return {v.x() / kL, v.y() / kL};
}

double Tank::spin(int i) const { return bt_->bodies[i]->getAngularVelocity().z(); }

bool Tank::Poses(std::vector<Pose>& out) const {
  out.resize(static_cast<size_t>(n_));
  for (int i = 0; i < n_; ++i) out[i] = pose(i);
  return true;
}

double Tank::OffPlane(int i) const {
  const btTransform& t = bt_->bodies[i]->getCenterOfMassTransform();
  btScalar yaw, pitch, roll;
  t.getBasis().getEulerZYX(yaw, pitch, roll);
  return std::max({std::abs(t.getOrigin().z() / kL), std::abs(static_cast<double>(pitch)), std::abs(static_cast<double>(roll))});
}

void Tank::TEST_UseBulletDefaults() {
  bt_->broadphase.m_prediction = 0;
  for (auto& b : bt_->bodies) b->setFlags(b->getFlags() | BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY);
}

bool Tank::latched(int robot, int slot) const { return latch_at_[Port(robot, slot)] != 0; }

void Tank::Place(int i, Pose p, Vec2 v, double w) {
  btTransform t;
  t.setIdentity();
  t.setOrigin(ToBt(p.x_m, p.y_m));
  t.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(p.yaw_rad)));
  btRigidBody& b = *bt_->bodies[i];
  b.setCenterOfMassTransform(t);
  b.setLinearVelocity(ToBt(v.x, v.y));
  b.setAngularVelocity(btVector3(0, 0, static_cast<btScalar>(w)));
  b.clearForces();
}

void Tank::Advance() {
  ApplyForces();
  bt_->world.stepSimulation(static_cast<btScalar>(m_.step_s), 0);
  t_ += m_.step_s;
  ++stats_.steps;
  CheckBodies();
}

bool Tank::Step(const LatchTable& latches, std::vector<Touch>& touches) {
  Advance();
  if (latching_) FindTouches(latches, touches);
  return true;
}

void Tank::ApplyForces() {
  if (t_ >= next_noise_) {
    for (Vec2& f : noise_) f = {m_.noise_sigma_n * rng_.Gaussian(), m_.noise_sigma_n * rng_.Gaussian()};
    next_noise_ = t_ + m_.NoisePeriod() - 1e-9;
  }
  // Each body's drag depends on that body alone: over the pool.
  bt_->pool.For(n_, kBodiesPerRange, [this](int, int begin, int end) {
    for (int i = begin; i < end; ++i) PushBody(i);
  });
}

void Tank::PushBody(int i) {
  btRigidBody& b = *bt_->bodies[i];
  const btTransform& t = b.getCenterOfMassTransform();
  PlanarState s;
  s.p = {t.getOrigin().x() / kL, t.getOrigin().y() / kL};
  s.yaw = YawOf(t);
  s.v = {b.getLinearVelocity().x() / kL, b.getLinearVelocity().y() / kL};
  s.w = b.getAngularVelocity().z();
  unsigned wetted = 0;
  for (int k = 0; k < 4; ++k) wetted |= latch_at_[Port(i, k + 1)] ? 0u : 1u << k;
  const PlanarWrench d = FaceDrag(m_, *flow_, s, wetted);
  // Newtons to kg cm / s^2, N m to kg cm^2 / s^2.
  b.applyCentralForce(ToBt(d.f.x + noise_[i].x, d.f.y + noise_[i].y));
  b.applyTorque(btVector3(0, 0, static_cast<btScalar>(d.torque * kL * kL)));
}

void Tank::CheckBodies() {
  // Each body on its own, over the pool; the counts by range, then summed.
  std::vector<Stats> found(static_cast<size_t>(bt_->pool.Ranges(n_, kBodiesPerRange)));
  bt_->pool.For(n_, kBodiesPerRange, [&](int range, int begin, int end) {
    for (int i = begin; i < end; ++i) CheckBody(i, found[static_cast<size_t>(range)]);
  });
  for (const Stats& f : found) {
    stats_.numerical_resets += f.numerical_resets;
    stats_.wall_escapes += f.wall_escapes;
  }
}

void Tank::CheckBody(int i, Stats& found) {
  // A centre beyond the wall's inner face has gone through it.
  const double R = m_.tank_radius_m;
  const double inside = m_.tank_radius_m - m_.side_m;
  btRigidBody& b = *bt_->bodies[i];
  btTransform t = b.getCenterOfMassTransform();
  const btVector3 o = t.getOrigin();
  const bool bad = !std::isfinite(o.x()) || !std::isfinite(o.y()) || !std::isfinite(b.getLinearVelocity().x()) ||
                   !std::isfinite(b.getLinearVelocity().y()) || !std::isfinite(b.getAngularVelocity().z()) ||
                   !std::isfinite(t.getRotation().z());
  if (bad) {
    // Put it back at the centre of the tank, at rest; the count says so.
    ++found.numerical_resets;
    Place(i, {0, 0, 0});
    return;
  }
  const double r = std::hypot(o.x(), o.y()) / kL;
  if (r > R) {
    ++found.wall_escapes;
    const double k = inside / r;
    t.setOrigin(btVector3(o.x() * static_cast<btScalar>(k), o.y() * static_cast<btScalar>(k), 0));
    b.setCenterOfMassTransform(t);
    b.setLinearVelocity(btVector3(0, 0, 0));
  }
}

void Tank::FindTouches(const LatchTable& latches, std::vector<Touch>& touches) {
  const Assemblies& as = latches.assemblies();
  // A spatial hash of centres: two modules whose connectors can meet are
  // within a side plus the capture distance of each other.
  const double reach = m_.side_m + m_.capture_distance_m;
  const double cell = reach;
  const int cells = static_cast<int>(std::ceil(2 * m_.tank_radius_m / cell)) + 2;
  grid_head_.assign(static_cast<size_t>(cells) * cells, -1);
  grid_next_.assign(n_, -1);
  std::vector<Pose>& poses = poses_;
  poses.resize(static_cast<size_t>(n_));
  bt_->pool.For(n_, kBodiesPerRange, [&](int, int begin, int end) {
    for (int i = begin; i < end; ++i) poses[i] = pose(i);
  });
  auto cell_of = [&](const Pose& p, int& cx, int& cy) {
    cx = std::clamp(static_cast<int>((p.x_m + m_.tank_radius_m) / cell) + 1, 0, cells - 1);
    cy = std::clamp(static_cast<int>((p.y_m + m_.tank_radius_m) / cell) + 1, 0, cells - 1);
  };
  for (int i = n_ - 1; i >= 0; --i) {
    int cx, cy;
    cell_of(poses[i], cx, cy);
    int& head = grid_head_[static_cast<size_t>(cy) * cells + cx];
    grid_next_[i] = head;
    head = i;
  }
  for (int i = 0; i < n_; ++i) {
    if (latches.reserved(i) || as.free_slots(i) == 0) continue;
    int cx, cy;
    cell_of(poses[i], cx, cy);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int gx = cx + dx, gy = cy + dy;
        if (gx < 0 || gy < 0 || gx >= cells || gy >= cells) continue;
        for (int j = grid_head_[static_cast<size_t>(gy) * cells + gx]; j >= 0; j = grid_next_[j]) {
          if (j <= i || as.component(i) == as.component(j)) continue;
          const double ddx = poses[j].x_m - poses[i].x_m, ddy = poses[j].y_m - poses[i].y_m;
          if (ddx * ddx + ddy * ddy > reach * reach) continue;
          const auto f = FaceToFace(m_, poses[i], poses[j]);
          if (!f) continue;
          const int si = f->slot_a, sj = f->slot_b;
          if (off_until_[Port(i, si)] > t_ || off_until_[Port(j, sj)] > t_) continue;
          if (!latches.CanOpen(i, si, j, sj)) continue;
          touches.push_back({i, si, j, sj});
          ++stats_.touches;
        }
      }
    }
  }
}

void Tank::OnOpened(const LatchTable::Latch& l) {
  Bullet& b = *bt_;
  // The connectors' frames: at each face's centre, x along the face's
  // normal; B's is turned half a turn so that the two faces oppose. The
  // constraint pulls the pair into line, as the magnets do.
  const double half = m_.side_m / 2 * kL;
  auto frame = [&](int slot, double extra) {
    const double a = (slot - 1) * M_PI / 2;
    btTransform f;
    f.setIdentity();
    f.setOrigin(btVector3(static_cast<btScalar>(half * std::cos(a)), static_cast<btScalar>(half * std::sin(a)), 0));
    f.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(a + extra)));
    return f;
  };
  auto c = std::make_unique<btFixedConstraint>(*b.bodies[l.a], *b.bodies[l.b], frame(l.sa, 0), frame(l.sb, M_PI));
  b.world.addConstraint(c.get(), /*disableCollisionsBetweenLinkedBodies=*/true);
  b.latches[l.id] = std::move(c);
  latch_at_[Port(l.a, l.sa)] = l.id;
  latch_at_[Port(l.b, l.sb)] = l.id;
}

void Tank::OnReleased(const LatchTable::Latch& l) {
  Bullet& b = *bt_;
  auto it = b.latches.find(l.id);
  if (it == b.latches.end()) return;
  b.world.removeConstraint(it->second.get());
  b.latches.erase(it);
  latch_at_[Port(l.a, l.sa)] = 0;
  latch_at_[Port(l.b, l.sb)] = 0;
  off_until_[Port(l.a, l.sa)] = t_ + m_.refractory_s;
  off_until_[Port(l.b, l.sb)] = t_ + m_.refractory_s;
}

}  // namespace flotilla::world
