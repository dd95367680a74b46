#include "world/globe_track.h"

#include <cmath>
#include <map>

namespace flotilla::world {

namespace {

// The tracks, each in time order.
std::map<int, std::vector<TrackPoint>> ByTrack(const std::vector<TrackPoint>& all) {
  std::map<int, std::vector<TrackPoint>> out;
  for (const TrackPoint& p : all) out[p.track].push_back(p);
  return out;
}

}  // namespace

FlowField FlowFromTrack(const std::vector<TrackPoint>& track, const GlobeModel& g, double R, int cells,
                        TrackFieldReport* report) {
  FlowField f = FlowField::Still(R, cells);
  std::vector<Vec2> sum(static_cast<size_t>(cells) * cells);
  std::vector<int> count(sum.size(), 0);
  const double k = 0.5 * g.water_density_kgm3 * g.area_m2 * g.drag_coefficient;
  TrackFieldReport rep;
  for (const auto& [id, pts] : ByTrack(track)) {
    for (size_t i = 1; i + 1 < pts.size(); ++i) {
      const TrackPoint &a = pts[i - 1], &b = pts[i], &c = pts[i + 1];
      const double h1 = b.t_s - a.t_s, h2 = c.t_s - b.t_s;
      if (!(h1 > 0 && h2 > 0)) continue;
      const Vec2 v{(c.x_m - a.x_m) / (h1 + h2), (c.y_m - a.y_m) / (h1 + h2)};
      const Vec2 acc{2 * ((c.x_m - b.x_m) / h2 - (b.x_m - a.x_m) / h1) / (h1 + h2),
                     2 * ((c.y_m - b.y_m) / h2 - (b.y_m - a.y_m) / h1) / (h1 + h2)};
      const double am = std::hypot(acc.x, acc.y);
      Vec2 water = v;
      if (am > 0) {
        const double s = g.mass_kg / std::sqrt(k * g.mass_kg * am);
        water = {v.x + s * acc.x, v.y + s * acc.y};
      }
      // Outside the grid (also a position no tank has): not a sample.
      const double fi = (b.x_m + R) / f.cell_size(), fj = (b.y_m + R) / f.cell_size();
      if (!(fi >= 0 && fj >= 0 && fi < cells && fj < cells)) continue;
      const int ci = static_cast<int>(fi), cj = static_cast<int>(fj);
      const size_t at = static_cast<size_t>(cj) * cells + ci;
      sum[at].x += water.x;
      sum[at].y += water.y;
      ++count[at];
      ++rep.samples;
    }
  }
  std::vector<char> known(sum.size(), 0), inside(sum.size(), 0);
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      const size_t at = static_cast<size_t>(j) * cells + i;
      const Vec2 c = f.CellCentre(i, j);
      inside[at] = c.x * c.x + c.y * c.y <= R * R;
      if (inside[at] && count[at] > 0) {
        f.cell(i, j) = {sum[at].x / count[at], sum[at].y / count[at]};
        known[at] = 1;
        ++rep.cells_observed;
      }
    }
  }
  // Fill the unvisited cells inside the tank, ring by ring from the known.
  for (bool grew = true; grew;) {
    grew = false;
    std::vector<char> next = known;
    for (int j = 0; j < cells; ++j) {
      for (int i = 0; i < cells; ++i) {
        const size_t at = static_cast<size_t>(j) * cells + i;
        if (!inside[at] || known[at]) continue;
        Vec2 s{};
        int n = 0;
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            const int x = i + di, y = j + dj;
            if (x < 0 || y < 0 || x >= cells || y >= cells) continue;
            const size_t b = static_cast<size_t>(y) * cells + x;
            if (!known[b]) continue;
            s.x += f.cell(x, y).x;
            s.y += f.cell(x, y).y;
            ++n;
          }
        }
        if (n == 0) continue;
        f.cell(i, j) = {s.x / n, s.y / n};
        next[at] = 1;
        ++rep.cells_filled;
        grew = true;
      }
    }
    known.swap(next);
  }
  if (report) *report = rep;
  return f;
}

std::vector<TrackPoint> SimulateGlobe(const FlowField& field, const GlobeModel& g, double R, double duration_s,
                                      double sample_s, double noise_n, Rng rng, int track, double step_s) {
  std::vector<TrackPoint> out;
  const double k = 0.5 * g.water_density_kgm3 * g.area_m2 * g.drag_coefficient;
  const double reach = R - g.diameter_m / 2;
  // Start at a random place in the tank, moving with the water.
  Vec2 p{};
  do {
    p = {(2 * rng.Uniform() - 1) * reach, (2 * rng.Uniform() - 1) * reach};
  } while (p.x * p.x + p.y * p.y > reach * reach);
  Vec2 v = field.At(p.x, p.y);
  double next_sample = 0;
  const long steps = std::lround(duration_s / step_s);
  for (long s = 0; s <= steps; ++s) {
    const double t = s * step_s;
    if (t >= next_sample - 1e-9) {
      out.push_back({track, t, p.x, p.y});
      next_sample += sample_s;
    }
    const Vec2 w = field.At(p.x, p.y);
    const Vec2 u{w.x - v.x, w.y - v.y};
    const double um = std::hypot(u.x, u.y);
    const Vec2 f{k * um * u.x + noise_n * rng.Gaussian(), k * um * u.y + noise_n * rng.Gaussian()};
    v.x += f.x / g.mass_kg * step_s;
    v.y += f.y / g.mass_kg * step_s;
    p.x += v.x * step_s;
    p.y += v.y * step_s;
    const double r = std::hypot(p.x, p.y);
    if (r > reach) {
      // Reflect off the wall: the radial velocity turns inwards.
      const Vec2 n{p.x / r, p.y / r};
      const double vn = v.x * n.x + v.y * n.y;
      if (vn > 0) {
        v.x -= 2 * vn * n.x;
        v.y -= 2 * vn * n.y;
      }
      p = {n.x * reach, n.y * reach};
    }
  }
  return out;
}

StepStats Steps(const std::vector<TrackPoint>& track) {
  StepStats s;
  for (const auto& [id, pts] : ByTrack(track)) {
    double last_heading = 0;
    bool have = false;
    for (size_t i = 1; i < pts.size(); ++i) {
      const double dx = pts[i].x_m - pts[i - 1].x_m, dy = pts[i].y_m - pts[i - 1].y_m;
      const double len = std::hypot(dx, dy);
      s.lengths.push_back(len);
      if (len == 0) continue;
      const double heading = std::atan2(dy, dx);
      if (have) s.angles.push_back(std::remainder(heading - last_heading, 2 * M_PI));
      last_heading = heading;
      have = true;
    }
  }
  return s;
}

}  // namespace flotilla::world
