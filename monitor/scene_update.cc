#include "monitor/scene_update.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace flotilla::monitor {

namespace {

// A colour for a sub-assembly key (the dashboard's palette: 24 hues).
foxglove::Color Rgb(double r, double g, double b) {
  foxglove::Color c;
  c.set_r(r);
  c.set_g(g);
  c.set_b(b);
  c.set_a(1);
  return c;
}

foxglove::Color KeyColour(uint32_t key, bool free, bool lost) {
  if (lost) return Rgb(0.19, 0.21, 0.24);
  if (free) return Rgb(0.36, 0.42, 0.49);
  const double hue = static_cast<double>(((key + 1) * 2654435761u) % 24) / 4.0;  // 0..6
  const double x = 1 - std::abs(std::fmod(hue, 2.0) - 1);
  const double rgb[6][3] = {{1, x, 0}, {x, 1, 0}, {0, 1, x}, {0, x, 1}, {x, 0, 1}, {1, 0, x}};
  const double* v = rgb[std::min(5, static_cast<int>(hue))];
  return Rgb(0.25 + 0.7 * v[0], 0.25 + 0.7 * v[1], 0.25 + 0.7 * v[2]);
}

}  // namespace

foxglove::SceneUpdate SceneUpdateOf(const pb::PoseBlock& p, double side_m, const Tracker* t) {
  foxglove::SceneUpdate u;
  const double side = side_m > 0 ? side_m : 0.035;
  const int64_t sim = std::max<int64_t>(0, p.sim_time_ns());
  const int n = std::min({p.x_m_size(), p.y_m_size(), p.yaw_rad_size()});
  for (int k = 0; k < n; ++k) {
    const int robot = static_cast<int>(p.first_robot()) + k;
    foxglove::SceneEntity* e = u.add_entities();
    e->mutable_timestamp()->set_seconds(sim / 1'000'000'000);
    e->mutable_timestamp()->set_nanos(static_cast<int32_t>(sim % 1'000'000'000));
    e->set_frame_id("tank");
    e->set_id("robot-" + std::to_string(robot));
    foxglove::CubePrimitive* c = e->add_cubes();
    c->mutable_pose()->mutable_position()->set_x(p.x_m(k));
    c->mutable_pose()->mutable_position()->set_y(p.y_m(k));
    c->mutable_pose()->mutable_orientation()->set_z(std::sin(p.yaw_rad(k) / 2));
    c->mutable_pose()->mutable_orientation()->set_w(std::cos(p.yaw_rad(k) / 2));
    c->mutable_size()->set_x(side);
    c->mutable_size()->set_y(side);
    c->mutable_size()->set_z(side * 0.7);
    bool free = true, lost = false;
    uint32_t key = static_cast<uint32_t>(robot);
    if (t && robot < t->modules()) {
      key = static_cast<uint32_t>(t->AssemblyKey(robot));
      free = t->assemblies().component_size(t->assemblies().component(robot)) < 2;
      lost = t->robots()[robot].lost;
    }
    *c->mutable_color() = KeyColour(key, free, lost);
  }
  return u;
}

}  // namespace flotilla::monitor
