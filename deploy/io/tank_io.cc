#include "deploy/io/tank_io.h"

#include <cmath>
#include <filesystem>

#include "deploy/io/flow_io.h"

namespace flotilla::deploy {

namespace {

constexpr double kDeg = M_PI / 180;

}  // namespace

namespace {

// The tank's model: the scenario's fields over the paper's defaults.
void ModelFromProto(const pb::Tank& t, world::TankModel& m) {
  if (t.has_radius_m()) m.tank_radius_m = t.radius_m();
  if (t.has_wall_segments()) m.wall_segments = static_cast<int>(t.wall_segments());
  if (t.has_side_m()) m.side_m = t.side_m();
  if (t.has_depth_m()) m.depth_m = t.depth_m();
  if (t.has_mass_kg()) m.mass_kg = t.mass_kg();
  if (t.has_inertia_kgm2()) m.inertia_kgm2 = t.inertia_kgm2();
  if (t.has_restitution()) m.restitution = t.restitution();
  if (t.has_friction()) m.friction = t.friction();
  if (t.has_water_density_kgm3()) m.water_density_kgm3 = t.water_density_kgm3();
  if (t.has_drag_coefficient()) m.drag_coefficient = t.drag_coefficient();
  if (t.has_sections_per_face()) m.sections_per_face = static_cast<int>(t.sections_per_face());
  if (t.has_noise_sigma_n()) m.noise_sigma_n = t.noise_sigma_n();
  if (t.has_noise_period_s()) m.noise_period_s = t.noise_period_s();
  if (t.has_capture_distance_m()) m.capture_distance_m = t.capture_distance_m();
  if (t.has_capture_angle_deg()) m.capture_angle_rad = t.capture_angle_deg() * kDeg;
  if (t.has_refractory_s()) m.refractory_s = t.refractory_s();
  if (t.has_step_s()) m.step_s = t.step_s();
  if (t.has_solver_iterations()) m.solver_iterations = static_cast<int>(t.solver_iterations());
}

// The flow from a CSV file (relative to the scenario), which must cover the tank.
Status FlowFromFile(const pb::Tank& t, const SourceMap& where, const std::string& scenario_path, TankConfig& c) {
  const world::TankModel& m = c.setup.model;
  std::filesystem::path file = t.flow_file();
  if (file.is_relative() && !scenario_path.empty()) file = std::filesystem::path(scenario_path).parent_path() / file;
  auto f = LoadFlowCsv(file.string());
  if (!f.ok()) return f.status().WithPrefix(where.At("flow_file"));
  if (f->half_extent() < m.tank_radius_m * (1 - 1e-6)) {
    return Status::InvalidArgument(where.At("flow_file") + ": the field covers a square of half width " +
                                   std::to_string(f->half_extent()) + " m, less than the tank's radius " +
                                   std::to_string(m.tank_radius_m) + " m");
  }
  c.setup.flow = std::make_shared<const world::FlowField>(std::move(f).value());
  c.resolved.set_flow_file(std::filesystem::absolute(file).lexically_normal().string());
  return Status::Ok();
}

// The synthetic flow of the tank's pumps, checked, and written back resolved.
Status FlowFromPumps(const pb::Tank& t, const SourceMap& where, TankConfig& c) {
  const world::TankModel& m = c.setup.model;
  const pb::Pumps& p = t.pumps();
  const SourceMap pw = where.Nested("pumps");
  world::PumpModel pm;
  if (p.has_count()) pm.pumps = static_cast<int>(p.count());
  if (p.has_first_pump_deg()) pm.first_pump_rad = p.first_pump_deg() * kDeg;
  if (p.has_jet_angle_deg()) pm.jet_angle_rad = p.jet_angle_deg() * kDeg;
  if (p.has_jet_length_m()) pm.jet_length_m = p.jet_length_m();
  if (p.has_jet_width_m()) pm.jet_width_m = p.jet_width_m();
  if (p.has_jet_spread()) pm.jet_spread = p.jet_spread();
  if (p.has_swirl()) pm.swirl = p.swirl();
  if (p.has_mean_speed_ms()) pm.mean_speed_ms = p.mean_speed_ms();
  if (pm.pumps < 0 || pm.pumps > 64) return Status::InvalidArgument(pw.At("count") + ": tank.pumps.count must lie in 0..64");
  if (!(pm.jet_length_m > 0)) return Status::InvalidArgument(pw.At("jet_length_m") + ": must be > 0");
  if (!(pm.jet_width_m > 0)) return Status::InvalidArgument(pw.At("jet_width_m") + ": must be > 0");
  if (!(pm.jet_spread >= 0)) return Status::InvalidArgument(pw.At("jet_spread") + ": must be >= 0");
  if (!(pm.mean_speed_ms >= 0)) return Status::InvalidArgument(pw.At("mean_speed_ms") + ": must be >= 0");
  if (!(std::abs(pm.jet_angle_rad) < M_PI / 2)) {
    return Status::InvalidArgument(pw.At("jet_angle_deg") + ": must lie in (-90, 90) degrees");
  }
  const int cells = t.flow_cells() ? static_cast<int>(t.flow_cells()) : 50;
  if (cells < 2 || cells > 2000) return Status::InvalidArgument(where.At("flow_cells") + ": must lie in 2..2000");
  c.setup.flow = std::make_shared<const world::FlowField>(world::SyntheticFlow(pm, m.tank_radius_m, cells));
  pb::Pumps* rp = c.resolved.mutable_pumps();
  rp->set_count(static_cast<uint32_t>(pm.pumps));
  rp->set_first_pump_deg(pm.first_pump_rad / kDeg);
  rp->set_jet_angle_deg(pm.jet_angle_rad / kDeg);
  rp->set_jet_length_m(pm.jet_length_m);
  rp->set_jet_width_m(pm.jet_width_m);
  rp->set_jet_spread(pm.jet_spread);
  rp->set_swirl(pm.swirl);
  rp->set_mean_speed_ms(pm.mean_speed_ms);
  c.resolved.set_flow_cells(static_cast<uint32_t>(cells));
  return Status::Ok();
}

// The resolved model, so that a plan gives every process the same tank.
void WriteResolved(TankConfig& c) {
  const world::TankModel& m = c.setup.model;
  pb::Tank& r = c.resolved;
  r.set_radius_m(m.tank_radius_m);
  r.set_wall_segments(static_cast<uint32_t>(m.wall_segments));
  r.set_side_m(m.side_m);
  r.set_depth_m(m.depth_m);
  r.set_mass_kg(m.mass_kg);
  r.set_inertia_kgm2(m.inertia_kgm2);
  r.set_restitution(m.restitution);
  r.set_friction(m.friction);
  r.set_water_density_kgm3(m.water_density_kgm3);
  r.set_drag_coefficient(m.drag_coefficient);
  r.set_sections_per_face(static_cast<uint32_t>(m.sections_per_face));
  r.set_noise_sigma_n(m.noise_sigma_n);
  r.set_noise_period_s(m.noise_period_s);
  r.set_capture_distance_m(m.capture_distance_m);
  r.set_capture_angle_deg(m.capture_angle_rad / kDeg);
  r.set_refractory_s(m.refractory_s);
  r.set_step_s(m.step_s);
  r.set_solver_iterations(static_cast<uint32_t>(m.solver_iterations));
  r.set_duration_s(c.duration_s);
  r.set_sample_every_s(c.sample_every_s);
}

}  // namespace

StatusOr<TankConfig> TankFromProto(const pb::Tank& t, const SourceMap& where, const std::string& scenario_path) {
  TankConfig c;
  world::TankModel& m = c.setup.model;
  ModelFromProto(t, m);
  if (Status s = world::CheckTankModel(m); !s.ok()) {
    // The message starts with the field's name: say where it was written.
    const std::string field = s.message().substr(0, s.message().find(':'));
    return Status::InvalidArgument(where.At(field) + ": tank." + s.message());
  }
  c.duration_s = t.duration_s() > 0 ? t.duration_s() : 3600;
  c.sample_every_s = t.sample_every_s() > 0 ? t.sample_every_s() : 10;
  if (t.duration_s() < 0) return Status::InvalidArgument(where.At("duration_s") + ": tank.duration_s must be > 0");
  if (t.sample_every_s() < 0) return Status::InvalidArgument(where.At("sample_every_s") + ": tank.sample_every_s must be > 0");
  c.resolved = t;
  const Status flow = t.has_flow_file() ? FlowFromFile(t, where, scenario_path, c) : FlowFromPumps(t, where, c);
  if (!flow.ok()) return flow;
  WriteResolved(c);
  return c;
}

}  // namespace flotilla::deploy
