// Tracked trajectories as CSV: `track,t_s,x_m,y_m` after a header line, one
// row per position; rows of one track in time order.
#pragma once

#include <string>
#include <vector>

#include "synth/status.h"
#include "world/globe_track.h"

namespace flotilla::deploy {

StatusOr<std::vector<world::TrackPoint>> LoadTrackCsv(const std::string& path);
// `text` as read from `path` (named in errors).
StatusOr<std::vector<world::TrackPoint>> ParseTrackCsv(const std::string& path, const std::string& text);
std::string TrackCsv(const std::vector<world::TrackPoint>& track);

}  // namespace flotilla::deploy
