#include "monitor/scene.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <numbers>
#include <unordered_map>

#include "synth/rule.h"
#include "synth/shape_id.h"

namespace flotilla::monitor {

namespace {

using nlohmann::json;

const char* StateName(int s) {
  switch (s) {
    case 0: return "waiting";
    case 1: return "running";
    case 2: return "stopped";
    case 3: return "paused";
  }
  return "unknown";
}

const char* ReasonName(int r) {
  switch (r) {
    case 1: return "target yield reached";
    case 2: return "time limit";
    case 3: return "stopped by request";
    case 4: return "robots not discovered in time";
    case 5: return "world failure";
  }
  return "";
}

json HistogramJson(const Histogram& h) {
  json bins = json::array();
  for (int i = 0; i < h.bins(); ++i) bins.push_back(h.count(i));
  json edges = json::array();
  for (int i = 0; i + 1 < h.bins(); ++i) edges.push_back(h.edge(i));
  return {{"edges", edges}, {"counts", bins}, {"total", h.total()}, {"p50", h.Quantile(0.5)},
          {"p99", h.Quantile(0.99)}, {"max", h.max()}};
}

std::string RunJson(const Tracker& t, const MonitorState& m) {
  const WorldObs& w = t.world();
  const Counts& c = t.counts();
  json j = {
      {"t", w.t},
      {"state", StateName(w.state)},
      {"reason", ReasonName(w.reason)},
      {"rtf", w.real_time_factor},
      {"run_id", w.run_id},
      {"expected", w.expected},
      {"discovered", w.discovered},
      {"alive", w.alive},
      {"yield", t.yield()},
      {"max_yield", t.max_yield()},
      {"world_yield", w.yield},
      {"world_max_yield", w.max_yield},
      {"counts",
       {{"encounters", w.encounters},
        {"contacts", w.contacts},
        {"links", c.links},
        {"unlinks", c.unlinks},
        {"updates", c.updates},
        {"resets", c.resets},
        {"halves", c.halves},
        {"bonds_formed", c.bonds_formed},
        {"bonds_broken", c.bonds_broken},
        {"inconsistent", c.inconsistent},
        {"wrong_structures", c.wrong_structures},
        {"lost", c.lost},
        {"world_links", w.links},
        {"world_unlinks", w.unlinks},
        {"world_wrong_structures", w.wrong_structures},
        {"stale_firings", w.stale_firings},
        {"bonds_lost", w.bonds_lost},
        {"timeout_releases", w.timeout_releases},
        {"faults", t.fault_count()}}},
      {"monitor",
       {{"bus", m.bus},
        {"writers", m.writers_matched},
        {"joined_at", m.joined_at_s},
        {"rejected", m.rejected},
        {"notice", m.notice}}},
  };
  if (m.timeline) {
    const TimelineState& r = *m.timeline;
    j["replay"] = {{"start", r.start_s}, {"end", r.end_s}, {"t", r.position_s}, {"playing", r.playing},
                   {"speed", r.speed}, {"note", r.note}};
  }
  return j.dump();
}

std::string TablesJson(const Tracker& t) {
  const CascadeCounts& k = t.cascades();
  json j = {{"firings", t.rule_firings()},
            {"propagation_sim", HistogramJson(t.propagation_sim())},
            {"propagation_wall", HistogramJson(t.propagation_wall())},
            {"bus_hop", HistogramJson(t.bus_hop())},
            {"cascades", {{"open", k.open - k.done - k.superseded}, {"done", k.done}, {"no_update", k.no_update},
                          {"superseded", k.superseded}}}};
  return j.dump();
}

// Every sub-assembly of two or more modules: its members laid out in its
// own frame (module spacings), its bonds, and a key of its shape so that
// the dashboard groups equal shapes.
std::string AssembliesJson(const Tracker& t) {
  const world::Assemblies& as = t.assemblies();
  const int n = as.connectors();
  json list = json::array();
  int free = 0;
  std::vector<char> done(t.modules(), 0);
  std::unordered_map<int, int> index_of;
  for (int r = 0; r < t.modules(); ++r) {
    const int c = as.component(r);
    if (done[r]) continue;
    const std::vector<int>& members = as.members(c);
    for (int m : members) done[m] = 1;
    if (members.size() < 2) {
      ++free;
      continue;
    }
    index_of.clear();
    for (size_t i = 0; i < members.size(); ++i) index_of[members[i]] = static_cast<int>(i);
    synth::Structure s{n, static_cast<int>(members.size()), {}};
    json cells = json::array(), bonds = json::array();
    for (size_t i = 0; i < members.size(); ++i) {
      const int m = members[i];
      cells.push_back({m, as.layout_x(m), as.layout_y(m), as.orientation(m)});
      for (int sl = 1; sl <= n; ++sl) {
        const int p = as.partner(m, sl);
        if (p <= m) continue;
        s.bonds.push_back({static_cast<int>(i), sl, index_of[p], as.partner_slot(m, sl)});
        bonds.push_back({m, sl, p, as.partner_slot(m, sl)});
      }
    }
    char shape[20];
    std::snprintf(shape, sizeof shape, "%016zx", std::hash<std::string>()(synth::ShapeIdOf(s)));
    list.push_back({{"key", *std::min_element(members.begin(), members.end())},
                    {"size", members.size()},
                    {"target", as.is_target(c)},
                    {"shape", shape},
                    {"cells", cells},
                    {"bonds", bonds}});
  }
  return json{{"free", free}, {"list", list}}.dump();
}

// The sub-assembly key of every robot (its component's least member), one
// pass over the components.
std::vector<uint32_t> AssemblyKeys(const world::Assemblies& as, int n) {
  std::vector<uint32_t> key(n, 0);
  std::vector<char> keyed(n, 0);
  for (int r = 0; r < n; ++r) {
    if (keyed[r]) continue;
    const std::vector<int>& members = as.members(as.component(r));
    const uint32_t k = static_cast<uint32_t>(*std::min_element(members.begin(), members.end()));
    for (int v : members) {
      key[v] = k;
      keyed[v] = 1;
    }
  }
  return key;
}

void FillRobots(const Tracker& t, Scene& s) {
  const int n = t.modules();
  const world::Assemblies& as = t.assemblies();
  const std::vector<uint32_t> key = AssemblyKeys(as, n);
  s.robots.resize(n);
  for (int r = 0; r < n; ++r) {
    const RobotView& v = t.robots()[r];
    SceneRobot& o = s.robots[r];
    o.label_a = v.label.a;
    o.label_n = static_cast<uint8_t>(v.label.n);
    o.latched = v.latched;
    o.bonded = v.bonded;
    o.flags = static_cast<uint8_t>((v.seen ? kSeen : 0) | (v.lost ? kLost : 0) | (v.ended ? kEnded : 0) |
                                   (v.busy ? kBusy : 0) | (v.has_pose ? kHasPose : 0) |
                                   (as.is_target(as.component(r)) ? kInTarget : 0));
    o.assembly = key[r];
    o.committed = v.committed;
    o.aborted = v.aborted;
  }
}

// Poses quantized, int16 over a little more than the tank's radius (0.02 mm
// a unit at 120 cm); the previous scene's when no new block came.
void FillPoses(const Tracker& t, const RunDescription& d, const PoseState& poses, const Scene* previous, Scene& s) {
  const int n = t.modules();
  s.pose_scale_m = std::max(d.tank_radius_m, 0.01) * 1.25 / 32767.0;
  s.pose_seq = poses.seq;
  s.pose_stamp_ns = poses.stamp_ns;
  if (previous && previous->pose_seq == poses.seq && previous->qx.size() == static_cast<size_t>(n)) {
    s.qx = previous->qx;
    s.qy = previous->qy;
    s.qyaw = previous->qyaw;
    return;
  }
  s.qx.resize(n);
  s.qy.resize(n);
  s.qyaw.resize(n);
  auto q = [&](double x) {
    return static_cast<int16_t>(std::clamp(std::lround(x / s.pose_scale_m), -32767L, 32767L));
  };
  for (int r = 0; r < n; ++r) {
    const RobotView& v = t.robots()[r];
    s.qx[r] = q(v.x);
    s.qy[r] = q(v.y);
    double turn = v.yaw / (2 * std::numbers::pi);
    turn -= std::floor(turn);
    s.qyaw[r] = static_cast<uint16_t>(std::lround(turn * 65536.0) & 0xFFFF);
  }
}

// The tables and the layouts: the previous scene's while they are fresh
// enough (or unchanged), since they are the costly parts to write.
void FillSlowParts(const Tracker& t, const Scene* previous, int64_t now_ns, Scene& s) {
  const bool tables_fresh = previous && previous->tables_json &&
                            (previous->tables_version == t.version() || now_ns - previous->tables_made_ns < kTablesEveryNs);
  if (tables_fresh) {
    s.tables_version = previous->tables_version;
    s.tables_made_ns = previous->tables_made_ns;
    s.tables_json = previous->tables_json;
  } else {
    s.tables_version = t.version();
    s.tables_made_ns = now_ns;
    s.tables_json = std::make_shared<const std::string>(TablesJson(t));
  }
  const bool layout_fresh = previous && previous->assemblies_json &&
                            (previous->layout_version == t.layout_version() ||
                             now_ns - previous->layout_made_ns < kLayoutEveryNs);
  if (layout_fresh) {
    s.layout_version = previous->layout_version;
    s.layout_made_ns = previous->layout_made_ns;
    s.assemblies_json = previous->assemblies_json;
  } else {
    s.layout_version = t.layout_version();
    s.layout_made_ns = now_ns;
    s.assemblies_json = std::make_shared<const std::string>(AssembliesJson(t));
  }
}

}  // namespace

std::shared_ptr<const Scene> MakeScene(const Tracker& t, const RunDescription& d, const MonitorState& m,
                                       const PoseState& poses, uint64_t run_version,
                                       std::shared_ptr<const std::string> hello, const Scene* previous,
                                       uint64_t seq, int64_t now_ns) {
  auto s = std::make_shared<Scene>();
  s->seq = seq;
  s->run_version = run_version;
  s->hello = std::move(hello);
  s->sim_t = t.now();
  s->made_ns = now_ns;
  s->spatial = d.spatial;
  FillRobots(t, *s);
  if (d.spatial) FillPoses(t, d, poses, previous, *s);
  s->run_json = RunJson(t, m);
  FillSlowParts(t, previous, now_ns, *s);
  s->timeline = t.yield_timeline();
  s->faults.assign(t.faults().begin(), t.faults().end());
  return s;
}

std::string HelloJson(const RunDescription& d, bool token_required, bool controls) {
  const int n = d.ruleset.connectors();
  json rules = json::array();
  for (size_t i = 0; i < d.ruleset.rules().size(); ++i) {
    const synth::Rule& r = d.ruleset.rules()[i];
    static const char* kKinds[] = {"link", "update", "unlink"};
    rules.push_back({{"index", i},
                     {"kind", r.reverse ? "reverse" : kKinds[static_cast<int>(r.kind)]},
                     {"text", synth::ToString(r, n)}});
  }
  json cells = json::array(), bonds = json::array();
  for (const synth::Point& p : d.target.cells()) cells.push_back({p.x, p.y});
  for (const synth::Edge& e : d.target.edges()) bonds.push_back({e.a, e.slot_a, e.b, e.slot_b});
  json j = {{"type", "hello"},
            {"version", 1},
            {"run_id", d.run_id},
            {"domain", d.domain_id},
            {"name", d.name},
            {"run_dir", d.run_dir},
            {"world", d.spatial ? "tank" : "well-mixed"},
            {"modules", d.modules},
            {"connectors", n},
            {"robots_per_process", d.robots_per_process},
            {"planned_rtf", d.real_time_factor},
            {"target", {{"name", d.target.name()}, {"size", d.target.size()}, {"cells", cells}, {"bonds", bonds}}},
            {"rules", rules},
            {"token_required", token_required},
            {"controls", controls}};
  if (d.spatial) {
    j["tank"] = {{"radius_m", d.tank_radius_m}, {"module_side_m", d.module_side_m}};
    const FlowGrid& f = d.flow;
    if (f.nx > 0 && f.ny > 0) {
      // Arrows on a grid of at most 25 x 25: every k-th cell.
      const int step = std::max(1, (std::max(f.nx, f.ny) + 24) / 25);
      json arrows = json::array();
      for (int jy = step / 2; jy < f.ny; jy += step) {
        for (int ix = step / 2; ix < f.nx; ix += step) {
          const size_t k = static_cast<size_t>(jy) * f.nx + ix;
          const double x = f.x0 + ix * f.cell_m, y = f.y0 + jy * f.cell_m;
          if (std::hypot(x, y) > d.tank_radius_m) continue;
          arrows.push_back({x, y, f.u[k], f.v[k]});
        }
      }
      j["flow"] = {{"arrows", arrows}, {"cell_m", f.cell_m * step}};
    }
  }
  return j.dump();
}

}  // namespace flotilla::monitor
