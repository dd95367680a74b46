// The tracked floating globe of the paper (section 5.2) and what its track
// tells: Eq. 2 turns the globe's velocity and acceleration into the water's
// velocity, averaged per grid cell (the paper's calibration of its flow);
// step lengths and step angles of a track compare a simulated trajectory
// with a reference by the Kolmogorov-Smirnov distance (the paper's test of
// its model, target under 0.2). A globe can also be simulated in a field, to
// make a reference where no tank is at hand.
#pragma once

#include <vector>

#include "agent/rng.h"
#include "world/flow_field.h"

namespace flotilla::world {

struct GlobeModel {
  double diameter_m = 0.03;
  double area_m2 = 7e-4;            // submerged cross-section (paper: 7 cm^2)
  double drag_coefficient = 0.47;   // a sphere's
  double mass_kg = 0.0131;          // [RECON] floats 25 mm deep: 1000 kg/m^3 times the cap's 13.1 cm^3
  double water_density_kgm3 = 1000;
};

// One tracked position; a track file may hold several experiments (`track`).
struct TrackPoint {
  int track = 0;
  double t_s = 0, x_m = 0, y_m = 0;
};

// Eq. 2, reconstructed from the drag law (the OCR garbles it): the water
// moves at v_flow = v + m a / sqrt(1/2 rho A C m |a|), i.e. it is ahead of
// the globe along the acceleration by the speed whose drag gives m a.
// Velocities and accelerations are central differences along each track.
// Cells the globe never visited inside the tank are filled from their
// neighbours (repeated averaging, the paper's "augmented"); outside the
// tank the water is still.
struct TrackFieldReport {
  int samples = 0;           // positions used
  int cells_observed = 0;    // inside the tank, with at least one sample
  int cells_filled = 0;      // inside the tank, filled from neighbours
};
FlowField FlowFromTrack(const std::vector<TrackPoint>& track, const GlobeModel& g, double tank_radius_m, int cells,
                        TrackFieldReport* report = nullptr);

// A globe carried by the field (Eq. 1 drag, a Gaussian force of sigma
// `noise_n` redrawn every `step_s`, reflected at the wall), sampled every
// `sample_s`.
std::vector<TrackPoint> SimulateGlobe(const FlowField& field, const GlobeModel& g, double tank_radius_m,
                                      double duration_s, double sample_s, double noise_n, Rng rng, int track = 0,
                                      double step_s = 1.0 / 240);

// Step lengths (m) and step angles (rad, the turn between successive steps,
// in (-pi, pi]) of each track.
struct StepStats {
  std::vector<double> lengths, angles;
};
StepStats Steps(const std::vector<TrackPoint>& track);

}  // namespace flotilla::world
