#include "world/history.h"

#include <algorithm>

namespace flotilla::world {

namespace {

std::string L(synth::Label l) { return "(" + std::to_string(l.a) + "," + std::to_string(l.n) + ")"; }

synth::RuleKind KindOf(AppKind k) {
  switch (k) {
    case AppKind::kLink: return synth::RuleKind::kLink;
    case AppKind::kUpdate: return synth::RuleKind::kUpdate;
    case AppKind::kUnlink: return synth::RuleKind::kUnlink;
  }
  return synth::RuleKind::kLink;
}

}  // namespace

CheckReport CheckHistory(const History& h, const synth::Ruleset& rules, double max_disagreement_s) {
  CheckReport rep;
  rep.applications = h.applications.size();
  const int n = rules.connectors();
  std::vector<synth::Label> label(h.modules);
  // bond[m * (N+1) + s] = partner module, or -1
  std::vector<int> bond(static_cast<size_t>(h.modules) * (n + 1), -1);
  auto bonded = [&](int m, int s) { return bond[m * (n + 1) + s]; };
  // Which robots are connected (for "different components" of a link).
  auto connected = [&](int a, int b) {
    std::vector<char> seen(h.modules, 0);
    std::vector<int> stack{a};
    seen[a] = 1;
    while (!stack.empty()) {
      const int m = stack.back();
      stack.pop_back();
      if (m == b) return true;
      for (int s = 1; s <= n; ++s) {
        const int p = bonded(m, s);
        if (p >= 0 && !seen[p]) {
          seen[p] = 1;
          stack.push_back(p);
        }
      }
    }
    return false;
  };
  // Per robot, the latest end of its applications so far (they come in order
  // of start, so an overlap shows as a start before that end).
  struct Busy {
    double until = -1;
    size_t index = 0;
  };
  std::vector<Busy> busy(h.modules);

  size_t next_loss = 0, next_reset = 0;
  for (size_t i = 0; i < h.applications.size(); ++i) {
    const Application& a = h.applications[i];
    // Robots that went back to the initial label before this application. A
    // robot resets when it loses a bond, and lets go of every bond it holds
    // (agent/controller.cc, OnReleased): the releases it asks for are bond
    // losses the world records, but a latch the world released by its
    // timeout before both keeps reached it was never bonded in the world's
    // table, though both robots had applied the link. Its robots' resets
    // end it here.
    for (; next_reset < h.resets.size() && h.resets[next_reset].t <= a.t_c; ++next_reset) {
      const LabelReset& r = h.resets[next_reset];
      if (r.robot < 0 || r.robot >= h.modules) continue;
      label[r.robot] = synth::Label{};
      for (int s = 1; s <= n; ++s) {
        const int peer = bonded(r.robot, s);
        if (peer < 0) continue;
        for (int ps = 1; ps <= n; ++ps) {
          if (bonded(peer, ps) == r.robot) bond[peer * (n + 1) + ps] = -1;
        }
        bond[r.robot * (n + 1) + s] = -1;
      }
    }
    // Bonds the world lost without a rule before this application.
    for (; next_loss < h.losses.size() && h.losses[next_loss].t <= a.t_c; ++next_loss) {
      const BondLoss& b = h.losses[next_loss];
      if (b.robot_a >= 0 && b.robot_a < h.modules && b.robot_b >= 0 && b.robot_b < h.modules && b.slot_a >= 1 &&
          b.slot_a <= n && b.slot_b >= 1 && b.slot_b <= n) {
        bond[b.robot_a * (n + 1) + b.slot_a] = -1;
        bond[b.robot_b * (n + 1) + b.slot_b] = -1;
      }
    }
    const std::string at = "application " + std::to_string(i) + " (txn " + std::to_string(a.txn) + ", t " +
                           std::to_string(a.t_c) + " s)";
    auto problem = [&](const std::string& what) { rep.problems.push_back(at + ": " + what); };
    if (a.robot_c < 0 || a.robot_c >= h.modules || a.robot_p < -1 || a.robot_p >= h.modules) {
      problem("robot out of range");
      continue;
    }
    if (a.rule >= rules.rules().size() || rules.rule(a.rule).kind != KindOf(a.kind)) {
      problem("rule " + std::to_string(a.rule) + " is not a rule of this kind");
      continue;
    }
    if (a.slot_c < 1 || a.slot_c > n || (a.robot_p >= 0 && (a.slot_p < 1 || a.slot_p > n))) {
      problem("connector out of range");
      continue;
    }
    if (a.robot_p < 0 || a.t_p < 0) {
      if (h.end_time_s > 0 && a.t_c >= h.end_time_s - max_disagreement_s) {  // in flight at the end
        label[a.robot_c] = a.after_c;
        continue;
      }
      // Its peer died before applying its half (given up by the world
      // after the application, a lease later at most): a death, not a
      // protocol fault. A peer the history does not name is any that died.
      const bool peer_died = std::any_of(h.deaths.begin(), h.deaths.end(), [&](const RobotDeath& d) {
        return (a.robot_p < 0 || d.robot == a.robot_p) && d.t >= a.t_c - max_disagreement_s;
      });
      if (peer_died) {
        label[a.robot_c] = a.after_c;
        continue;
      }
      // A transaction in doubt (its commit lost, its latch released by the
      // world's timeout): the robot that applied its half lost the bond
      // without a rule and took its initial label again, so the two ends
      // disagreed only until that reset (agent/controller.h, OnReleased).
      const bool undone = std::any_of(h.resets.begin() + static_cast<std::ptrdiff_t>(next_reset), h.resets.end(),
                                      [&](const LabelReset& r) {
                                        return r.robot == a.robot_c && r.t <= a.t_c + max_disagreement_s;
                                      });
      if (undone) {
        ++rep.undone_by_reset;
        label[a.robot_c] = a.after_c;
        continue;
      }
      problem("robot " + std::to_string(a.robot_c) + " applied its half of " +
              synth::ToString(rules.rule(a.rule), n) + " but its peer never did");
      label[a.robot_c] = a.after_c;  // keep replaying what the robot holds
      continue;
    }
    const synth::Rule& r = rules.rule(a.rule);
    // The labels must be what the robots held at that moment.
    if (a.before_c != label[a.robot_c]) {
      problem("robot " + std::to_string(a.robot_c) + " held " + L(label[a.robot_c]) + ", not " + L(a.before_c));
    }
    if (a.before_p != label[a.robot_p]) {
      problem("robot " + std::to_string(a.robot_p) + " held " + L(label[a.robot_p]) + ", not " + L(a.before_p));
    }
    // The rule must match those labels through those slots.
    const synth::RelLabel rc = synth::Rel(label[a.robot_c], a.slot_c, n), rp = synth::Rel(label[a.robot_p], a.slot_p, n);
    bool matches = false;
    for (const synth::Match& m : rules.Find(r.kind, rc, rp)) matches |= m.rule == a.rule && m.swapped == a.swapped;
    if (!matches) {
      problem(synth::ToString(r, n) + " does not apply to " + synth::ToString(rc, n) + " and " + synth::ToString(rp, n));
    }
    const synth::Label want_c = synth::WriteBack(r.rhs[a.swapped ? 1 : 0], a.slot_c, n);
    const synth::Label want_p = synth::WriteBack(r.rhs[a.swapped ? 0 : 1], a.slot_p, n);
    if (a.after_c != want_c || a.after_p != want_p) {
      problem("the labels written, " + L(a.after_c) + " and " + L(a.after_p) + ", are not the rule's " + L(want_c) +
              " and " + L(want_p));
    }
    // Bonds: a link joins two free connectors of separate sub-assemblies.
    const int pc = bonded(a.robot_c, a.slot_c), pp = bonded(a.robot_p, a.slot_p);
    if (a.kind == AppKind::kLink) {
      if (pc >= 0 || pp >= 0) problem("a link on a connector that is already bonded");
      if (connected(a.robot_c, a.robot_p)) problem("a link inside one sub-assembly");
      bond[a.robot_c * (n + 1) + a.slot_c] = a.robot_p;
      bond[a.robot_p * (n + 1) + a.slot_p] = a.robot_c;
    } else {
      if (pc != a.robot_p || pp != a.robot_c) problem("no bond between these connectors");
      if (a.kind == AppKind::kUnlink) {
        bond[a.robot_c * (n + 1) + a.slot_c] = -1;
        bond[a.robot_p * (n + 1) + a.slot_p] = -1;
      }
    }
    label[a.robot_c] = a.after_c;
    label[a.robot_p] = a.after_p;
    if (a.t_p - a.t_c > max_disagreement_s) {
      problem("the two ends disagreed for " + std::to_string(a.t_p - a.t_c) + " s (bound " +
              std::to_string(max_disagreement_s) + " s)");
    }
    const double from = std::min(a.t_c, a.t_p), to = std::max(a.t_c, a.t_p);
    for (int robot : {a.robot_c, a.robot_p}) {
      if (from < busy[robot].until) {
        problem("robot " + std::to_string(robot) + " is also in application " + std::to_string(busy[robot].index) +
                " at that time");
      }
      if (to >= busy[robot].until) busy[robot] = {to, i};
    }
  }
  return rep;
}

}  // namespace flotilla::world
