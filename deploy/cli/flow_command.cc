#include "deploy/cli/flow_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>

#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/io/flow_io.h"
#include "deploy/io/tank_io.h"
#include "deploy/io/track_io.h"
#include "monitor/flow_plot.h"
#include "world/globe_track.h"
#include "world/tank.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {

namespace {

// The tank and flow the command works in: a scenario's, a CSV field in the
// default tank, or the defaults.
StatusOr<TankConfig> LoadTank(const FlowArgs& a) {
  pb::Tank t;
  std::optional<Parsed<pb::Scenario>> parsed;
  if (!a.scenario_path.empty()) {
    auto p = LoadTextproto<pb::Scenario>(a.scenario_path);
    if (!p.ok()) return p.status();
    parsed = std::move(p).value();
    t = parsed->message.tank();
  }
  if (!a.field_path.empty()) t.set_flow_file(std::filesystem::absolute(a.field_path).string());
  const SourceMap map = parsed ? parsed->map().Nested("tank") : SourceMap("command line", nullptr, nullptr);
  return TankFromProto(t, map, a.scenario_path);
}

std::string Fixed(double v, int digits) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

Status WriteOutputs(const FlowArgs& a, const world::FlowField& f, double radius, const std::string& title) {
  if (!a.out_path.empty()) {
    if (Status s = WriteFileAtomically(a.out_path, FlowCsv(f)); !s.ok()) return s;
  }
  if (!a.svg_path.empty()) {
    if (Status s = WriteFileAtomically(a.svg_path, monitor::FlowQuiverSvg(title, f, radius)); !s.ok()) return s;
  }
  return Status::Ok();
}

}  // namespace

CLI::App* AddFlowCommand(CLI::App& app, FlowArgs& a) {
  CLI::App* cmd = app.add_subcommand("flow", "The tank's flow field: show, derive from a tracked globe, calibrate");
  cmd->require_subcommand(1);
  a.show = cmd->add_subcommand("show", "Write a scenario's (or a CSV's) flow field as CSV and as an SVG quiver plot");
  a.show->add_option("scenario", a.scenario_path, "Scenario file: its tank's flow (default: the synthetic pumps)");
  a.show->add_option("--field", a.field_path, "A flow field CSV instead");
  a.show->add_option("-o,--output", a.out_path, "Write the field as CSV (i,j,x_m,y_m,vx_ms,vy_ms)");
  a.show->add_option("--svg", a.svg_path, "Write a quiver plot");

  a.from = cmd->add_subcommand("from-trajectory", "Derive a flow field from a tracked floating globe (paper Eq. 2)");
  a.from->add_option("track", a.track_path, "Track CSV: track,t_s,x_m,y_m")->required();
  a.from->add_option("-o,--output", a.out_path, "Write the field as CSV")->required();
  a.from->add_option("--svg", a.svg_path, "Write a quiver plot");
  a.from->add_option("--cells", a.cells, "Cells per side of the grid")->capture_default_str();
  a.from->add_option("--radius", a.radius_m, "Tank radius, m (default 0.6)");

  a.track = cmd->add_subcommand("track", "Simulate a tracked floating globe in a field (a reference track)");
  a.track->add_option("scenario", a.scenario_path, "Scenario file: its tank's flow");
  a.track->add_option("--field", a.field_path, "A flow field CSV instead");
  a.track->add_option("-o,--output", a.out_path, "Write the track CSV")->required();
  a.track->add_option("--duration", a.duration_s, "Simulated seconds per track")->capture_default_str();
  a.track->add_option("--tracks", a.tracks, "Independent tracks (experiments)")->capture_default_str();
  a.track->add_option("--sample", a.sample_s, "Seconds between tracked positions")->capture_default_str();
  a.track->add_option("--noise", a.noise_n, "Sigma of the random force on the globe, N")->capture_default_str();
  a.track->add_option("--seed", a.seed, "Seed")->capture_default_str();

  a.calibrate = cmd->add_subcommand(
      "calibrate", "Compare step lengths and angles of modules simulated in a field with a reference track (KS)");
  a.calibrate->add_option("track", a.track_path, "Reference track CSV")->required();
  a.calibrate->add_option("scenario", a.scenario_path, "Scenario file: its tank (model and flow)");
  a.calibrate->add_option("--field", a.field_path, "A flow field CSV instead of the scenario's");
  a.calibrate->add_option("--body", a.body, "What to simulate: lily (a module in the tank) or globe (the tracked globe)")
      ->check(CLI::IsMember({"lily", "globe"}))
      ->capture_default_str();
  a.calibrate->add_option("--noise", a.noise_n, "Globe: sigma of its random force, N")->capture_default_str();
  a.calibrate->add_option("--seed", a.seed, "Seed")->capture_default_str();
  a.calibrate->add_option("--max-ks", a.max_ks, "Fail (exit 1) if a KS distance is above this")->capture_default_str();
  return cmd;
}

namespace {

// flow from-trajectory: Eq. 2's field from a tracked globe.
Status FromTrajectory(const FlowArgs& a, std::ostream& out) {
  auto track = LoadTrackCsv(a.track_path);
  if (!track.ok()) return track.status();
  if (a.cells < 2 || a.cells > 2000) return Status::InvalidArgument("--cells must lie in 2..2000");
  if (a.radius_m < 0) return Status::InvalidArgument("--radius must be > 0");
  const double R = a.radius_m > 0 ? a.radius_m : world::TankModel{}.tank_radius_m;
  world::TrackFieldReport rep;
  const world::FlowField f = world::FlowFromTrack(*track, world::GlobeModel{}, R, a.cells, &rep);
  if (rep.cells_observed == 0) {
    return Status::InvalidArgument(a.track_path + ": no tracked position lies inside a tank of radius " + Fixed(R, 3) +
                                   " m");
  }
  if (Status s = WriteOutputs(a, f, R, "flow from " + a.track_path); !s.ok()) return s;
  out << "flow field from " << rep.samples << " tracked positions: " << rep.cells_observed << " cells observed, "
      << rep.cells_filled << " filled from neighbours; mean speed " << Fixed(f.MeanSpeed(R), 3) << " m/s\n";
  return Status::Ok();
}

// flow show: the tank's field as CSV and SVG.
Status Show(const FlowArgs& a, const TankConfig& tank, std::ostream& out) {
  const world::TankModel& m = tank.setup.model;
  const world::FlowField& field = *tank.setup.flow;
  if (a.out_path.empty() && a.svg_path.empty()) return Status::InvalidArgument("give -o FILE.csv and/or --svg FILE.svg");
  const std::string source =
      a.field_path.empty() ? (a.scenario_path.empty() ? std::string("synthetic pumps") : a.scenario_path) : a.field_path;
  if (Status s = WriteOutputs(a, field, m.tank_radius_m, source); !s.ok()) return s;
  out << field.cells() << " x " << field.cells() << " cells, mean speed " << Fixed(field.MeanSpeed(m.tank_radius_m), 3)
      << " m/s over the tank\n";
  return Status::Ok();
}

// flow track: simulated globes floating on the tank's field.
Status Track(const FlowArgs& a, const TankConfig& tank, std::ostream& out) {
  const world::TankModel& m = tank.setup.model;
  if (!(a.duration_s > 0) || !(a.sample_s > 0) || a.tracks < 1 || !(a.noise_n >= 0)) {
    return Status::InvalidArgument("--duration and --sample must be > 0, --tracks >= 1, --noise >= 0");
  }
  std::vector<world::TrackPoint> all;
  for (int k = 0; k < a.tracks; ++k) {
    auto t = world::SimulateGlobe(*tank.setup.flow, world::GlobeModel{}, m.tank_radius_m, a.duration_s, a.sample_s,
                                  a.noise_n, Rng(a.seed, static_cast<uint64_t>(k)), k);
    all.insert(all.end(), t.begin(), t.end());
  }
  if (Status s = WriteFileAtomically(a.out_path, TrackCsv(all)); !s.ok()) return s;
  out << a.tracks << " tracks of " << a.duration_s << " s, " << all.size() << " positions\n";
  return Status::Ok();
}

// A lone module (or globe) per reference track, as long, sampled as often.
std::vector<world::TrackPoint> SimulateLikeTracks(const FlowArgs& a, const TankConfig& tank,
                                                  const std::map<int, std::vector<world::TrackPoint>>& tracks,
                                                  double dt) {
  const world::TankModel& m = tank.setup.model;
  std::vector<world::TrackPoint> sim;
  for (const auto& [id, pts] : tracks) {
    const double duration = pts.back().t_s - pts.front().t_s;
    const Rng rng(a.seed, static_cast<uint64_t>(id));
    if (a.body == "globe") {
      auto t = world::SimulateGlobe(*tank.setup.flow, world::GlobeModel{}, m.tank_radius_m, duration, dt, a.noise_n,
                                    rng, id);
      sim.insert(sim.end(), t.begin(), t.end());
      continue;
    }
    world::Tank t(m, tank.setup.flow, 1, rng);
    const int every = std::max(1, static_cast<int>(std::lround(dt / m.step_s)));
    const long steps = std::lround(duration / m.step_s);
    for (long s = 0; s <= steps; ++s) {
      if (s % every == 0) sim.push_back({id, t.time(), t.pose(0).x_m, t.pose(0).y_m});
      t.Advance();
    }
  }
  return sim;
}

double Mean(const std::vector<double>& v, bool absolute) {
  double s = 0;
  for (double x : v) s += absolute ? std::abs(x) : x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

// flow calibrate: a simulated body's steps against a tracked one's (KS of
// step lengths and turning angles); the exit code says whether they agree.
StatusOr<int> Calibrate(const FlowArgs& a, const TankConfig& tank, std::ostream& out) {
  const world::TankModel& m = tank.setup.model;
  auto ref = LoadTrackCsv(a.track_path);
  if (!ref.ok()) return ref.status();
  std::map<int, std::vector<world::TrackPoint>> tracks;
  for (const world::TrackPoint& p : *ref) tracks[p.track].push_back(p);
  std::vector<double> dts;
  for (const auto& [id, pts] : tracks) {
    for (size_t i = 1; i < pts.size(); ++i) dts.push_back(pts[i].t_s - pts[i - 1].t_s);
  }
  const double dt = dts.empty() ? 0 : world::Quantile(dts, 0.5);
  if (!(dt >= m.step_s)) {
    return Status::InvalidArgument(a.track_path + ": positions every " + Fixed(dt, 4) +
                                   " s, finer than the tank's step " + Fixed(m.step_s, 4) + " s");
  }
  const std::vector<world::TrackPoint> sim = SimulateLikeTracks(a, tank, tracks, dt);
  const world::StepStats want = world::Steps(*ref), got = world::Steps(sim);
  const world::KsResult len = world::KolmogorovSmirnov(want.lengths, got.lengths);
  const world::KsResult ang = world::KolmogorovSmirnov(want.angles, got.angles);
  out << "reference: " << tracks.size() << " tracks, " << ref->size() << " positions every " << Fixed(dt, 3) << " s\n"
      << "simulated: " << (a.body == "globe" ? "a globe" : "a lone module") << " per track (flow mean "
      << Fixed(tank.setup.flow->MeanSpeed(m.tank_radius_m), 3) << " m/s, noise "
      << (a.body == "globe" ? a.noise_n : m.noise_sigma_n) << " N)\n"
      << "  step length: KS distance " << Fixed(len.d, 3) << " (mean " << Fixed(1000 * Mean(want.lengths, false), 2)
      << " mm reference, " << Fixed(1000 * Mean(got.lengths, false), 2) << " mm simulated) "
      << (len.d <= a.max_ks ? "ok" : "ABOVE") << " (target < " << a.max_ks << ")\n"
      << "  step angle:  KS distance " << Fixed(ang.d, 3) << " (mean |turn| " << Fixed(Mean(want.angles, true), 3)
      << " rad reference, " << Fixed(Mean(got.angles, true), 3) << " rad simulated) "
      << (ang.d <= a.max_ks ? "ok" : "ABOVE") << "\n";
  return len.d <= a.max_ks && ang.d <= a.max_ks ? kExitDone : kExitRunFailed;
}

}  // namespace

int RunFlow(const FlowArgs& a, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla flow: " << s.message() << "\n";
    return ExitCodeFor(s);
  };
  if (*a.from) {
    const Status st = FromTrajectory(a, out);
    return st.ok() ? kExitDone : fail(st);
  }
  auto tank = LoadTank(a);
  if (!tank.ok()) return fail(tank.status());
  if (*a.show || *a.track) {
    const Status st = *a.show ? Show(a, *tank, out) : Track(a, *tank, out);
    return st.ok() ? kExitDone : fail(st);
  }
  auto code = Calibrate(a, *tank, out);
  return code.ok() ? *code : fail(code.status());
}

}  // namespace flotilla::deploy
