#include "world/flow_field.h"

#include <algorithm>
#include <cmath>

namespace flotilla::world {

FlowField::FlowField(double half_extent_m, int cells, std::vector<Vec2> v)
    : half_(half_extent_m), n_(cells), inv_cell_(cells / (2 * half_extent_m)), v_(std::move(v)) {
  v_.resize(static_cast<size_t>(n_) * n_);
}

FlowField FlowField::Still(double half_extent_m, int cells) {
  return FlowField(half_extent_m, cells, std::vector<Vec2>(static_cast<size_t>(cells) * cells));
}

double FlowField::MeanSpeed(double radius) const {
  double sum = 0;
  int count = 0;
  for (int j = 0; j < n_; ++j) {
    for (int i = 0; i < n_; ++i) {
      const Vec2 c = CellCentre(i, j);
      if (c.x * c.x + c.y * c.y > radius * radius) continue;
      sum += std::hypot(cell(i, j).x, cell(i, j).y);
      ++count;
    }
  }
  return count ? sum / count : 0;
}

FlowField SyntheticFlow(const PumpModel& p, double R, int cells) {
  FlowField f = FlowField::Still(R, cells);
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      const Vec2 c = f.CellCentre(i, j);
      const double r = std::hypot(c.x, c.y);
      if (r > R) continue;  // outside the tank the water does not move
      Vec2 v{};
      // The swirl.
      if (r > 0) {
        const double vt = p.swirl * 4 * (r / R) * (1 - r / R);
        v.x += -vt * c.y / r;
        v.y += vt * c.x / r;
      }
      // The jets.
      for (int k = 0; k < p.pumps; ++k) {
        const double phi = p.first_pump_rad + 2 * M_PI * k / p.pumps;
        const Vec2 nozzle{R * std::cos(phi), R * std::sin(phi)};
        // Inward normal turned towards the counter-clockwise tangent.
        const double dir = phi + M_PI - p.jet_angle_rad;
        const Vec2 d{std::cos(dir), std::sin(dir)};
        const double s = (c.x - nozzle.x) * d.x + (c.y - nozzle.y) * d.y;
        if (s < 0) continue;
        const double q = -(c.x - nozzle.x) * d.y + (c.y - nozzle.y) * d.x;
        const double w = p.jet_width_m + p.jet_spread * s;
        const double speed = std::exp(-s / p.jet_length_m) * std::exp(-q * q / (2 * w * w));
        v.x += speed * d.x;
        v.y += speed * d.y;
      }
      // No flow through the wall.
      if (r > 0) {
        const double vr = (v.x * c.x + v.y * c.y) / r;
        const double fade = std::clamp((R - r) / (0.1 * R), 0.0, 1.0);
        if (vr > 0) {
          v.x -= (1 - fade) * vr * c.x / r;
          v.y -= (1 - fade) * vr * c.y / r;
        }
      }
      f.cell(i, j) = v;
    }
  }
  const double mean = f.MeanSpeed(R);
  if (mean > 0) {
    const double k = p.mean_speed_ms / mean;
    for (int j = 0; j < cells; ++j) {
      for (int i = 0; i < cells; ++i) {
        f.cell(i, j).x *= k;
        f.cell(i, j).y *= k;
      }
    }
  }
  return f;
}

}  // namespace flotilla::world
