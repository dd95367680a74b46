// An SVG quiver plot of a flow field over the tank: an arrow per cell (every
// k-th cell on fine grids), its length proportional to the speed and its
// colour from slow (blue) to fast (red), with the tank's wall.
#pragma once

#include <string>

#include "world/flow_field.h"

namespace flotilla::monitor {

std::string FlowQuiverSvg(const std::string& title, const world::FlowField& f, double tank_radius_m);

}  // namespace flotilla::monitor
