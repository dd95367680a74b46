#include "world/connectors.h"

#include <cmath>

namespace flotilla::world {

namespace {

// The slot whose normal points most nearly in direction `dir`.
int SlotToward(double yaw, double dir) {
  const double rel = std::remainder(dir - yaw, 2 * M_PI);
  const int k = static_cast<int>(std::lround(rel / (M_PI / 2)));
  return ((k % 4) + 4) % 4 + 1;
}

}  // namespace

Vec2 ConnectorNormal(const Pose& p, int slot) {
  const double a = p.yaw_rad + (slot - 1) * M_PI / 2;
  return {std::cos(a), std::sin(a)};
}

Vec2 ConnectorCentre(const TankModel& m, const Pose& p, int slot) {
  const Vec2 n = ConnectorNormal(p, slot);
  return {p.x_m + m.side_m / 2 * n.x, p.y_m + m.side_m / 2 * n.y};
}

std::optional<Facing> FaceToFace(const TankModel& m, const Pose& a, const Pose& b) {
  const double toward = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
  const Facing f{SlotToward(a.yaw_rad, toward), SlotToward(b.yaw_rad, toward + M_PI)};
  const Vec2 na = ConnectorNormal(a, f.slot_a), nb = ConnectorNormal(b, f.slot_b);
  if (-(na.x * nb.x + na.y * nb.y) < std::cos(m.capture_angle_rad)) return std::nullopt;
  const Vec2 ca = ConnectorCentre(m, a, f.slot_a), cb = ConnectorCentre(m, b, f.slot_b);
  if (std::hypot(ca.x - cb.x, ca.y - cb.y) > m.capture_distance_m) return std::nullopt;
  return f;
}

}  // namespace flotilla::world
