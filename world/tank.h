// The spatial world (paper section 5.2) on Bullet: Lily modules floating in a
// round tank, carried by a flow field (world/flow_field.h) through the drag
// of world/hydrodynamics.h, shaken by a Gaussian force, colliding with each
// other and the wall, and latching connector to connector. An Environment:
// each step proposes the connectors that came face to face as Touches, and
// the world's latch table decides; an open latch is a fixed constraint until
// the world releases it, after which both connectors rest for a refractory
// time. Bodies move in the plane only (x, y, yaw).
//
// A step, in order: (1) drag and noise on every body, (2) Bullet collides and
// integrates (world/parallel_bullet.h), (3) numerical trouble is caught and
// counted, (4) connectors face to face are found and proposed. Owns its
// Bullet world and its threads: not copyable.
#pragma once

#include <memory>
#include <vector>

#include "agent/rng.h"
#include "world/connectors.h"
#include "world/environment.h"
#include "world/flow_field.h"
#include "world/tank_model.h"

namespace flotilla::world {

class Tank : public Environment {
 public:
  struct Stats {
    uint64_t steps = 0;
    uint64_t touches = 0;           // proposed to the latch table
    uint64_t numerical_resets = 0;  // bodies whose state became NaN, put back at rest
    uint64_t wall_escapes = 0;      // bodies found outside the wall, put back inside
  };

  // `modules` bodies placed at random (from `rng`) in the tank, apart and at
  // rest; the first step ends at `start_s` + step. A step's per-body work
  // (the drag, Bullet's narrowphase and integration) is shared out over
  // `threads` threads; the tank moves the same, bit for bit, on any number.
  Tank(const TankModel& model, std::shared_ptr<const FlowField> flow, int modules, Rng rng, double start_s = 0,
       int threads = 1);
  ~Tank() override;
  Tank(const Tank&) = delete;
  Tank& operator=(const Tank&) = delete;

  double next_time() const override { return t_ + m_.step_s; }
  bool Step(const LatchTable& latches, std::vector<Touch>& touches) override;
  void OnOpened(const LatchTable::Latch& l) override;
  void OnReleased(const LatchTable::Latch& l) override;
  bool Poses(std::vector<Pose>& out) const override;

  // Stages 1-3 alone: moves the bodies one step without proposing contacts
  // (a lone module, a calibration).
  void Advance();

  double time() const { return t_; }
  int modules() const { return n_; }
  const TankModel& model() const { return m_; }
  Pose pose(int i) const;
  Vec2 velocity(int i) const;
  double spin(int i) const;  // rad/s
  // How far module i has left the plane: the larger of |z| (m) and its tilt (rad).
  double OffPlane(int i) const;
  const Stats& stats() const { return stats_; }
  bool latched(int robot, int slot) const;

  // Test hooks: put a module somewhere, moving; stop proposing touches
  // (bodies then only collide).
  void TEST_Place(int i, Pose p, Vec2 v = {}, double w = 0) { Place(i, p, v, w); }
  void TEST_SetLatching(bool on) { latching_ = on; }
  // Step as Bullet's defaults would, without the tank's two shortcuts (no
  // slack ahead of a moving box in the broadphase, the gyroscopic torque
  // solved for): the tank as it was, to compare with.
  void TEST_UseBulletDefaults();

 private:
  struct Bullet;  // the Bullet world and its bodies (tank.cc)
  void AddModules(int modules);
  void Place(int i, Pose p, Vec2 v = {}, double w = 0);
  void ApplyForces();
  void PushBody(int i);  // its drag and noise
  void CheckBodies();
  void CheckBody(int i, Stats& found);  // counts what it put right in `found`
  void FindTouches(const LatchTable& latches, std::vector<Touch>& touches);
  size_t Port(int robot, int slot) const { return static_cast<size_t>(robot) * 4 + slot - 1; }

  const TankModel m_;
  const int n_;
  std::shared_ptr<const FlowField> flow_;
  Rng rng_;
  double t_;
  double next_noise_ = 0;
  std::unique_ptr<Bullet> bt_;
  std::vector<Vec2> noise_;                    // the noise force held on each body (N)
  std::vector<uint64_t> latch_at_;             // by port: the latch id holding it, 0 for none
  std::vector<double> off_until_;              // by port: refractory until then
  std::vector<int> grid_head_, grid_next_;     // the spatial hash of FindTouches
  std::vector<Pose> poses_;                    // FindTouches' poses of this step
  bool latching_ = true;
  Stats stats_;
};

}  // namespace flotilla::world
