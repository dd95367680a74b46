#include "world/hydrodynamics.h"

#include <cmath>

namespace flotilla::world {

namespace {

// Face k's outward normal in the body frame, (cos, sin) of k quarter turns,
// computed once as the loop below computed it each time.
struct FaceNormals {
  double x[4], y[4];
  FaceNormals() {
    for (int face = 0; face < 4; ++face) {
      const double a = face * M_PI / 2;
      x[face] = std::cos(a);
      y[face] = std::sin(a);
    }
  }
};

}  // namespace

PlanarWrench FaceDrag(const TankModel& m, const FlowField& flow, const PlanarState& s, unsigned wetted) {
  PlanarWrench out;
  const int n = m.sections_per_face;
  const double half = m.side_m / 2;
  const double section = m.side_m / n;
  // 1/2 rho C A for one section.
  const double k = 0.5 * m.water_density_kgm3 * m.drag_coefficient * section * m.depth_m;
  static const FaceNormals faces;
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  for (int face = 0; face < 4; ++face) {
    if (!(wetted & (1u << face))) continue;
    // Outward normal and tangent of this face, in the world frame.
    const double lx = faces.x[face], ly = faces.y[face];
    const Vec2 normal{c * lx - sn * ly, sn * lx + c * ly};
    const Vec2 tangent{-normal.y, normal.x};
    for (int i = 0; i < n; ++i) {
      const double along = -half + (i + 0.5) * section;
      // The section's centre relative to the body's centre.
      const Vec2 r{half * normal.x + along * tangent.x, half * normal.y + along * tangent.y};
      const Vec2 water = flow.At(s.p.x + r.x, s.p.y + r.y);
      // Velocity of the body's surface there: v + w x r.
      const Vec2 body{s.v.x - s.w * r.y, s.v.y + s.w * r.x};
      const Vec2 u{water.x - body.x, water.y - body.y};
      const double into = -(u.x * normal.x + u.y * normal.y);  // > 0: the water meets this face
      if (into <= 0) continue;
      // |F| = k |u|^2 cos(angle) = k |u| into, along u.
      const Vec2 f{k * into * u.x, k * into * u.y};
      out.f.x += f.x;
      out.f.y += f.y;
      out.torque += r.x * f.y - r.y * f.x;
    }
  }
  return out;
}

}  // namespace flotilla::world
