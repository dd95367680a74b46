#include "deploy/io/track_io.h"

#include <cmath>
#include <cstdio>
#include <map>

#include "deploy/io/numeric_csv.h"
#include "deploy/io/textproto.h"

namespace flotilla::deploy {

StatusOr<std::vector<world::TrackPoint>> LoadTrackCsv(const std::string& path) {
  auto text = ReadFile(path);
  if (!text.ok()) return text.status();
  return ParseTrackCsv(path, *text);
}

StatusOr<std::vector<world::TrackPoint>> ParseTrackCsv(const std::string& path, const std::string& text) {
  auto rows = ParseNumericCsv(path, text, "track,t_s,x_m,y_m");
  if (!rows.ok()) return rows.status();
  std::vector<world::TrackPoint> out;
  std::map<int, double> last_t;
  for (const NumericRow& r : *rows) {
    const std::vector<double>& v = r.values;
    auto bad = [&](const std::string& what) {
      return Status::InvalidArgument(path + ":" + std::to_string(r.line) + ": " + what);
    };
    if (v[0] != std::floor(v[0]) || v[0] < 0 || v[0] > 1e9) {
      return bad("the track id must be a whole number from 0 to 1000000000");
    }
    const int id = static_cast<int>(v[0]);
    if (auto it = last_t.find(id); it != last_t.end() && !(v[1] > it->second)) {
      char t[32];
      std::snprintf(t, sizeof t, "%g", v[1]);
      return bad(std::string("time ") + t + " s does not follow the track's previous time");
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
