// The constant model of the spatial world (paper section 5.2): the tank, the
// Lily module's body, the hydrodynamics and the latching connectors. SI
// units throughout; defaults are the paper's values where it gives them, and
// documented choices (docs/tank.md) where it does not.
#pragma once

#include <numbers>

#include "synth/status.h"

namespace flotilla::world {

struct TankModel {
  // The tank: a circular wall.
  double tank_radius_m = 0.60;        // 120 cm diameter
  int wall_segments = 72;             // boxes on the ring that make the wall

  // The module: a square of `side_m` floating `depth_m` deep.
  double side_m = 0.035;              // [RECON] the Lily is about 3.5 cm across
  double depth_m = 0.025;             // submerged depth, paper: 25 mm
  double mass_kg = 0.030625;          // floats at that depth: 1000 kg/m^3 * side^2 * depth
  double inertia_kgm2 = 0;            // about z; 0: a uniform square, mass * side^2 / 6
  double restitution = 0.3;           // of module-module and module-wall impacts
  double friction = 0.2;

  // Hydrodynamics: drag by Eq. 1 over each face in sections, plus noise.
  double water_density_kgm3 = 1000;
  double drag_coefficient = 0.7;      // C_Lily
  int sections_per_face = 10;
  double noise_sigma_n = 0.05;        // per axis, at the centre of mass: 50 mN
  // The noise force is drawn anew every `noise_period_s` and held in
  // between, so its effect does not change with the physics step. 0: every
  // physics step (then halving the step halves the velocity diffusion).
  double noise_period_s = 0;

  // Latching: connectors facing each other this close (centre to centre)
  // and this parallel latch.
  double capture_distance_m = 0.004;
  double capture_angle_rad = 15 * std::numbers::pi / 180;
  double refractory_s = 3;            // a released connector stays off this long

  // Integration.
  double step_s = 1.0 / 60;
  int solver_iterations = 10;

  double Inertia() const { return inertia_kgm2 > 0 ? inertia_kgm2 : mass_kg * side_m * side_m / 6; }
  double NoisePeriod() const { return noise_period_s > 0 ? noise_period_s : step_s; }
};

// Whether every parameter is usable; the error begins with the field's name
// in a scenario's `tank` (idl/flotilla.proto Tank), then a colon.
Status CheckTankModel(const TankModel& m);

// The most modules the tank takes: their footprints may cover 20 % of the
// water (random placement, bodies a diagonal apart, gets hard beyond, and
// the swarm jams).
int MaxModules(const TankModel& m);

}  // namespace flotilla::world
