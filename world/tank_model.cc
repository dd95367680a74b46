#include "world/tank_model.h"

#include <cmath>
#include <string>

namespace flotilla::world {

Status CheckTankModel(const TankModel& m) {
  auto bad = [](const char* field, const char* what) { return Status::InvalidArgument(std::string(field) + ": " + what); };
  if (!(m.tank_radius_m > 0)) return bad("radius_m", "must be > 0");
  if (m.wall_segments < 16) return bad("wall_segments", "must be at least 16");
  if (!(m.side_m > 0) || m.side_m * 4 > m.tank_radius_m) return bad("side_m", "must be > 0 and well inside the tank");
  if (!(m.depth_m > 0)) return bad("depth_m", "must be > 0");
  if (!(m.mass_kg > 0)) return bad("mass_kg", "must be > 0");
  if (m.inertia_kgm2 < 0) return bad("inertia_kgm2", "must be >= 0 (0: a uniform square)");
  if (!(m.restitution >= 0 && m.restitution <= 1)) return bad("restitution", "must lie in [0, 1]");
  if (!(m.friction >= 0)) return bad("friction", "must be >= 0");
  if (!(m.water_density_kgm3 > 0)) return bad("water_density_kgm3", "must be > 0");
  if (!(m.drag_coefficient >= 0)) return bad("drag_coefficient", "must be >= 0");
  if (m.sections_per_face < 1 || m.sections_per_face > 1000) return bad("sections_per_face", "must lie in 1..1000");
  if (!(m.noise_sigma_n >= 0)) return bad("noise_sigma_n", "must be >= 0");
  if (!(m.noise_period_s >= 0)) return bad("noise_period_s", "must be >= 0 (0: every step)");
  if (!(m.capture_distance_m > 0)) return bad("capture_distance_m", "must be > 0");
  if (!(m.capture_angle_rad > 0 && m.capture_angle_rad < M_PI / 4)) {
    return bad("capture_angle_deg", "must lie in (0, 45) degrees");
  }
  if (!(m.refractory_s >= 0)) return bad("refractory_s", "must be >= 0");
  if (!(m.step_s > 0 && m.step_s <= 0.1)) return bad("step_s", "must lie in (0, 0.1] s");
  if (m.solver_iterations < 1) return bad("solver_iterations", "must be >= 1");
  return Status::Ok();
}

int MaxModules(const TankModel& m) {
  return static_cast<int>(0.2 * M_PI * m.tank_radius_m * m.tank_radius_m / (m.side_m * m.side_m));
}

}  // namespace flotilla::world
