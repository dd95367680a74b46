// Where a square module's connectors are, and when two of them face each
// other closely enough to latch (the tank's capture rule). Slot k (1..4)
// faces the body's x axis turned by (k - 1) quarter turns, as the lattice's
// slot 1 faces east.
#pragma once

#include <optional>

#include "world/flow_field.h"
#include "world/tank_model.h"

namespace flotilla::world {

struct Pose {
  double x_m = 0, y_m = 0, yaw_rad = 0;
};

Vec2 ConnectorNormal(const Pose& p, int slot);
Vec2 ConnectorCentre(const TankModel& m, const Pose& p, int slot);

// The connectors of a and b that face each other, if they are within the
// capture angle of opposite and their centres within the capture distance;
// a corner or a face sliding past (offset) is not a contact.
struct Facing {
  int slot_a = 0, slot_b = 0;
};
std::optional<Facing> FaceToFace(const TankModel& m, const Pose& a, const Pose& b);

}  // namespace flotilla::world
