// The water's force on one floating module (paper section 5.2): Eq. 1,
// |F| = 1/2 rho A C |v_block - v_flow|^2, on each section of each wetted
// face, with the flow and the body's own velocity at that section, so that
// a flow that differs across the body turns it and a spinning body is slowed.
#pragma once

#include "world/flow_field.h"
#include "world/tank_model.h"

namespace flotilla::world {

// A planar rigid body's state: position (m), yaw (rad), velocity (m/s) and
// angular velocity (rad/s) about z.
struct PlanarState {
  Vec2 p;
  double yaw = 0;
  Vec2 v;
  double w = 0;
};

// A planar force (N) and torque about the centre of mass (N m).
struct PlanarWrench {
  Vec2 f;
  double torque = 0;
};

// The drag on a square module. Face k (slot k + 1: east, north, west, south
// in the body frame) is wetted when bit k of `wetted` is set; a face latched
// to a neighbour is not. A section feels the water when the water, relative
// to it, comes in through the face; its area is then projected on the
// relative velocity, so that a face square to the flow takes Eq. 1 in full
// and one parallel to it nothing.
PlanarWrench FaceDrag(const TankModel& m, const FlowField& flow, const PlanarState& s, unsigned wetted = 0xF);

}  // namespace flotilla::world
