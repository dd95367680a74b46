#include "deploy/report/run_description.h"

#include <algorithm>

#include "deploy/io/tank_io.h"

namespace flotilla::deploy {

StatusOr<monitor::RunDescription> DescribeRun(const LoadedPlan& plan) {
  const pb::RunPlan& p = plan.proto;
  monitor::RunDescription d;
  d.run_id = p.run_id();
  d.domain_id = p.domain_id();
  d.name = p.name();
  d.run_dir = p.run_dir();
  d.modules = static_cast<int>(p.modules());
  d.interventions = p.intervention_size();
  d.robots_per_process = static_cast<int>(std::max<uint32_t>(1, p.robots_per_process()));
  d.ruleset = plan.ruleset.ruleset;
  d.target = plan.ruleset.target;
  d.real_time_factor = p.real_time_factor();
  p.SerializeToString(&d.plan);
  if (p.world() == "tank") {
    auto tank = TankFromProto(p.tank(), SourceMap("the run's tank", nullptr, nullptr), p.run_dir() + "/plan.textproto");
    if (!tank.ok()) return tank.status();
    d.spatial = true;
    d.tank_radius_m = tank->setup.model.tank_radius_m;
    d.module_side_m = tank->setup.model.side_m;
    const world::FlowField& f = *tank->setup.flow;
    d.flow.nx = d.flow.ny = f.cells();
    d.flow.cell_m = f.cell_size();
    d.flow.x0 = f.CellCentre(0, 0).x;
    d.flow.y0 = f.CellCentre(0, 0).y;
    for (int j = 0; j < f.cells(); ++j) {
      for (int i = 0; i < f.cells(); ++i) {
        d.flow.u.push_back(static_cast<float>(f.cell(i, j).x));
        d.flow.v.push_back(static_cast<float>(f.cell(i, j).y));
      }
    }
  }
  return d;
}

StatusOr<monitor::RunDescription> DescribeRunBytes(const std::string& bytes) {
  auto plan = ParseRunPlan(bytes, "the run's description on the bus");
  if (!plan.ok()) return plan.status();
  return DescribeRun(*plan);
}

}  // namespace flotilla::deploy
