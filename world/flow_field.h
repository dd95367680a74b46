// The water's velocity over the tank: a square grid of cells (50 x 50 by
// default) covering the tank's bounding square, each holding the velocity at
// its centre, read anywhere by bilinear interpolation. A const value shared
// by every run of an ensemble.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace flotilla::world {

struct Vec2 {
  double x = 0, y = 0;
};

class FlowField {
 public:
  // `cells` x `cells` velocities (m/s) over [-half_extent, half_extent]^2,
  // row-major from the south-west corner: v[j * cells + i] is cell (i, j)
  // with centre x = -half + (i + 0.5) * cell size.
  FlowField(double half_extent_m, int cells, std::vector<Vec2> v);
  // Still water.
  static FlowField Still(double half_extent_m, int cells);

  // Bilinear between the four nearest cell centres; the edge cells' values
  // beyond the outermost centres.
  Vec2 At(double x, double y) const;

  int cells() const { return n_; }
  double half_extent() const { return half_; }
  double cell_size() const { return 2 * half_ / n_; }
  Vec2 CellCentre(int i, int j) const { return {-half_ + (i + 0.5) * cell_size(), -half_ + (j + 0.5) * cell_size()}; }
  const Vec2& cell(int i, int j) const { return v_[static_cast<size_t>(j) * n_ + i]; }
  Vec2& cell(int i, int j) { return v_[static_cast<size_t>(j) * n_ + i]; }
  // Mean speed over the cells whose centre lies within `radius` of the centre.
  double MeanSpeed(double radius) const;

 private:
  double half_;
  int n_;
  double inv_cell_;
  std::vector<Vec2> v_;
};

// The synthetic default: what peripheral pumps do to a round tank. Each pump
// on the wall drives a jet into the tank, turned `jet_angle_rad` from the
// inward normal towards the counter-clockwise tangent; the jet's speed decays
// as exp(-s / jet_length) along its axis and as a Gaussian of width
// jet_width + spread * s across it. The jets together drive a swirl,
// v_theta = swirl * 4 (r/R)(1 - r/R) (largest half way out). The outward
// radial part is faded to zero over the outer 10 % of the radius (no flow
// through the wall), and the field is scaled to `mean_speed_ms` over the tank.
struct PumpModel {
  int pumps = 4;
  double first_pump_rad = 0;          // the pumps are evenly spaced from here
  double jet_angle_rad = 0.9;         // about 52 degrees
  double jet_length_m = 0.45;
  double jet_width_m = 0.04;
  double jet_spread = 0.25;
  double swirl = 0.6;                 // relative to a jet at its nozzle (1)
  double mean_speed_ms = 0.15;        // [RECON] the paper's globe moved at about 0.2 m/s
};

FlowField SyntheticFlow(const PumpModel& p, double tank_radius_m, int cells = 50);

// Inline: the tank's drag reads the field 40 times a body a step.
inline Vec2 FlowField::At(double x, double y) const {
  if (n_ < 2) return v_.empty() ? Vec2{} : v_[0];
  // Continuous cell coordinates: centre of cell i at i.
  const double gx = std::clamp((x + half_) * inv_cell_ - 0.5, 0.0, n_ - 1.0);
  const double gy = std::clamp((y + half_) * inv_cell_ - 0.5, 0.0, n_ - 1.0);
  const int i = std::min(static_cast<int>(gx), n_ - 2);
  const int j = std::min(static_cast<int>(gy), n_ - 2);
  const double fx = gx - i, fy = gy - j;
  const Vec2& a = cell(i, j);
  const Vec2& b = cell(i + 1, j);
  const Vec2& c = cell(i, j + 1);
  const Vec2& d = cell(i + 1, j + 1);
  const double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  return {w00 * a.x + w10 * b.x + w01 * c.x + w11 * d.x, w00 * a.y + w10 * b.y + w01 * c.y + w11 * d.y};
}

}  // namespace flotilla::world
