#include "deploy/track_io.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "deploy/textproto.h"

namespace flotilla::deploy {

StatusOr<std::vector<world::TrackPoint>> LoadTrackCsv(const std::string& path) {
  auto text = ReadFile(path);
  if (!text.ok()) return text.status();
  std::istringstream in(*text);
  std::vector<world::TrackPoint> out;
  std::map<int, double> last_t;
  std::string line;
  int n = 0;
  auto bad = [&](const std::string& what) {
    return Status::InvalidArgument(path + ":" + std::to_string(n) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (out.empty() && line.rfind("track,", 0) == 0) {
      if (line != "track,t_s,x_m,y_m") return bad("expected the header track,t_s,x_m,y_m");
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (cells.size() != 4) return bad("expected 4 values (track,t_s,x_m,y_m), found " + std::to_string(cells.size()));
    double v[4];
    for (int k = 0; k < 4; ++k) {
      try {
        size_t used = 0;
        v[k] = std::stod(cells[k], &used);
        if (used != cells[k].size() || !std::isfinite(v[k])) throw std::invalid_argument("");
      } catch (...) {
        return bad("\"" + cells[k] + "\" is not a number");
      }
    }
    if (v[0] != std::floor(v[0]) || v[0] < 0) return bad("the track id must be a whole number >= 0");
    const int id = static_cast<int>(v[0]);
    if (auto it = last_t.find(id); it != last_t.end() && !(v[1] > it->second)) {
      return bad("time " + cells[1] + " s does not follow the track's previous time");
    }
    last_t[id] = v[1];
    out.push_back({id, v[1], v[2], v[3]});
  }
  if (out.size() < 3) return Status::InvalidArgument(path + ": a track needs at least 3 positions");
  return out;
}

std::string TrackCsv(const std::vector<world::TrackPoint>& track) {
  std::string out = "track,t_s,x_m,y_m\n";
  char buf[96];
  for (const world::TrackPoint& p : track) {
    std::snprintf(buf, sizeof buf, "%d,%.4f,%.6f,%.6f\n", p.track, p.t_s, p.x_m, p.y_m);
    out += buf;
  }
  return out;
}

}  // namespace flotilla::deploy
