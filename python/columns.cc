#include "python/columns.h"

#include <cmath>
#include <cstdint>

namespace flotilla::python {

namespace py = pybind11;

namespace {

double When(double t) { return t >= 0 ? t : std::nan(""); }

py::dict Applications(const std::vector<world::Application>& apps) {
  std::vector<uint64_t> txn;
  std::vector<uint8_t> kind;
  std::vector<uint32_t> rule, before_c_a, after_c_a, before_p_a, after_p_a;
  std::vector<uint16_t> before_c_n, after_c_n, before_p_n, after_p_n;
  std::vector<uint8_t> swapped;
  std::vector<int32_t> robot_c, slot_c, robot_p, slot_p;
  std::vector<double> t_c, t_p;
  for (const world::Application& a : apps) {
    txn.push_back(a.txn);
    kind.push_back(static_cast<uint8_t>(a.kind));
    rule.push_back(a.rule);
    swapped.push_back(a.swapped ? 1 : 0);
    robot_c.push_back(a.robot_c);
    slot_c.push_back(a.slot_c);
    robot_p.push_back(a.robot_p);
    slot_p.push_back(a.slot_p);
    before_c_a.push_back(a.before_c.a);
    before_c_n.push_back(a.before_c.n);
    after_c_a.push_back(a.after_c.a);
    after_c_n.push_back(a.after_c.n);
    before_p_a.push_back(a.before_p.a);
    before_p_n.push_back(a.before_p.n);
    after_p_a.push_back(a.after_p.a);
    after_p_n.push_back(a.after_p.n);
    t_c.push_back(When(a.t_c));
    t_p.push_back(When(a.t_p));
  }
  py::dict d;
  d["t_c"] = Array(t_c);
  d["t_p"] = Array(t_p);
  d["txn"] = Array(txn);
  d["kind"] = Array(kind);  // 0 link, 1 update, 2 unlink
  d["rule"] = Array(rule);
  d["swapped"] = Bools(swapped);
  d["robot_c"] = Array(robot_c);
  d["slot_c"] = Array(slot_c);
  d["robot_p"] = Array(robot_p);
  d["slot_p"] = Array(slot_p);
  d["before_c_a"] = Array(before_c_a);
  d["before_c_n"] = Array(before_c_n);
  d["after_c_a"] = Array(after_c_a);
  d["after_c_n"] = Array(after_c_n);
  d["before_p_a"] = Array(before_p_a);
  d["before_p_n"] = Array(before_p_n);
  d["after_p_a"] = Array(after_p_a);
  d["after_p_n"] = Array(after_p_n);
  return d;
}

}  // namespace

py::dict HistoryColumns(const world::History& h) {
  py::dict d;
  d["modules"] = h.modules;
  d["end_time"] = h.end_time_s;
  d["applications"] = Applications(h.applications);
  std::vector<double> lt;
  std::vector<int32_t> ra, sa, rb, sb;
  for (const world::BondLoss& l : h.losses) {
    lt.push_back(l.t);
    ra.push_back(l.robot_a);
    sa.push_back(l.slot_a);
    rb.push_back(l.robot_b);
    sb.push_back(l.slot_b);
  }
  py::dict losses;
  losses["t"] = Array(lt);
  losses["robot_a"] = Array(ra);
  losses["slot_a"] = Array(sa);
  losses["robot_b"] = Array(rb);
  losses["slot_b"] = Array(sb);
  d["losses"] = losses;
  std::vector<double> rt, dt;
  std::vector<int32_t> rr, dr;
  for (const world::LabelReset& r : h.resets) {
    rt.push_back(r.t);
    rr.push_back(r.robot);
  }
  for (const world::RobotDeath& x : h.deaths) {
    dt.push_back(x.t);
    dr.push_back(x.robot);
  }
  py::dict resets, deaths;
  resets["t"] = Array(rt);
  resets["robot"] = Array(rr);
  deaths["t"] = Array(dt);
  deaths["robot"] = Array(dr);
  d["resets"] = resets;
  d["deaths"] = deaths;
  return d;
}

}  // namespace flotilla::python
