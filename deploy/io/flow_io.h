// Flow fields as CSV: one row per cell, `i,j,x_m,y_m,vx_ms,vy_ms`, after a
// header line. The grid's size and extent come from the rows, which must
// cover every cell of a square grid once, centres where the extent puts them.
#pragma once

#include <string>

#include "synth/status.h"
#include "world/flow_field.h"

namespace flotilla::deploy {

StatusOr<world::FlowField> ParseFlowCsv(const std::string& path, const std::string& text);
StatusOr<world::FlowField> LoadFlowCsv(const std::string& path);
std::string FlowCsv(const world::FlowField& f);

}  // namespace flotilla::deploy
