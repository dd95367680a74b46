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

// The state the replay keeps: every robot's label and bonds, and the latest
// end of its applications so far (they come in order of start, so an
// overlap shows as a start before that end).
class Replay {
 public:
  Replay(const History& h, const synth::Ruleset& rules, double max_disagreement_s)
      : h_(h),
        rules_(rules),
        n_(rules.connectors()),
        bound_(max_disagreement_s),
        label_(h.modules),
        bond_(static_cast<size_t>(h.modules) * (n_ + 1), -1),
        busy_(h.modules) {}

  CheckReport Run() {
    rep_.applications = h_.applications.size();
    for (size_t i = 0; i < h_.applications.size(); ++i) {
      const Application& a = h_.applications[i];
      ResetBefore(a.t_c);
      LoseBondsBefore(a.t_c);
      at_ = "application " + std::to_string(i) + " (txn " + std::to_string(a.txn) + ", t " + std::to_string(a.t_c) +
            " s)";
      if (!InRange(a)) continue;
      if (a.robot_p < 0 || a.t_p < 0) {
        HalfWithoutPeer(a);
        continue;
      }
      CheckLabelsAndRule(a);
      CheckAndApplyBonds(a);
      label_[a.robot_c] = a.after_c;
      label_[a.robot_p] = a.after_p;
      CheckTiming(a, i);
    }
    return std::move(rep_);
  }

 private:
  struct Busy {
    double until = -1;
    size_t index = 0;
  };

  int& Bond(int m, int s) { return bond_[static_cast<size_t>(m) * (n_ + 1) + s]; }
  void Problem(const std::string& what) { rep_.problems.push_back(at_ + ": " + what); }

  // Which robots are connected (for "different components" of a link).
  bool Connected(int a, int b) {
    std::vector<char> seen(h_.modules, 0);
    std::vector<int> stack{a};
    seen[a] = 1;
    while (!stack.empty()) {
      const int m = stack.back();
      stack.pop_back();
      if (m == b) return true;
      for (int s = 1; s <= n_; ++s) {
        const int p = Bond(m, s);
        if (p >= 0 && !seen[p]) {
          seen[p] = 1;
          stack.push_back(p);
        }
      }
    }
    return false;
  }

  // Robots that went back to the initial label up to t. A robot resets when
  // it loses a bond, and lets go of every bond it holds (agent/controller.cc,
  // OnReleased): the releases it asks for are bond losses the world records,
  // but a latch the world released by its timeout before both keeps reached
  // it was never bonded in the world's table, though both robots had applied
  // the link. Its robots' resets end it here.
  void ResetBefore(double t) {
    for (; next_reset_ < h_.resets.size() && h_.resets[next_reset_].t <= t; ++next_reset_) {
      const int robot = h_.resets[next_reset_].robot;
      if (robot < 0 || robot >= h_.modules) continue;
      label_[robot] = synth::Label{};
      for (int s = 1; s <= n_; ++s) {
        const int peer = Bond(robot, s);
        if (peer < 0) continue;
        for (int ps = 1; ps <= n_; ++ps) {
          if (Bond(peer, ps) == robot) Bond(peer, ps) = -1;
        }
        Bond(robot, s) = -1;
      }
    }
  }

  // Bonds the world lost without a rule up to t.
  void LoseBondsBefore(double t) {
    for (; next_loss_ < h_.losses.size() && h_.losses[next_loss_].t <= t; ++next_loss_) {
      const BondLoss& b = h_.losses[next_loss_];
      if (b.robot_a >= 0 && b.robot_a < h_.modules && b.robot_b >= 0 && b.robot_b < h_.modules && b.slot_a >= 1 &&
          b.slot_a <= n_ && b.slot_b >= 1 && b.slot_b <= n_) {
        Bond(b.robot_a, b.slot_a) = -1;
        Bond(b.robot_b, b.slot_b) = -1;
      }
    }
  }

  bool InRange(const Application& a) {
    if (a.robot_c < 0 || a.robot_c >= h_.modules || a.robot_p < -1 || a.robot_p >= h_.modules) {
      Problem("robot out of range");
      return false;
    }
    if (a.rule >= rules_.rules().size() || rules_.rule(a.rule).kind != KindOf(a.kind)) {
      Problem("rule " + std::to_string(a.rule) + " is not a rule of this kind");
      return false;
    }
    if (a.slot_c < 1 || a.slot_c > n_ || (a.robot_p >= 0 && (a.slot_p < 1 || a.slot_p > n_))) {
      Problem("connector out of range");
      return false;
    }
    return true;
  }

  // A half whose peer's half never came is a fault unless the run ended
  // while it was in flight, the peer died, or a reset undid it in time.
  // Either way the replay goes on with what the robot holds.
  void HalfWithoutPeer(const Application& a) {
    label_[a.robot_c] = a.after_c;
    if (h_.end_time_s > 0 && a.t_c >= h_.end_time_s - bound_) return;  // in flight at the end
    // Its peer died before applying its half (given up by the world after
    // the application, a lease later at most): a death, not a protocol
    // fault. A peer the history does not name is any that died.
    const bool peer_died = std::any_of(h_.deaths.begin(), h_.deaths.end(), [&](const RobotDeath& d) {
      return (a.robot_p < 0 || d.robot == a.robot_p) && d.t >= a.t_c - bound_;
    });
    if (peer_died) return;
    // A transaction in doubt (its commit lost, its latch released by the
    // world's timeout): the robot that applied its half lost the bond
    // without a rule and took its initial label again, so the two ends
    // disagreed only until that reset (agent/controller.h, OnReleased).
    const bool undone = std::any_of(h_.resets.begin() + static_cast<std::ptrdiff_t>(next_reset_), h_.resets.end(),
                                    [&](const LabelReset& r) { return r.robot == a.robot_c && r.t <= a.t_c + bound_; });
    if (undone) {
      ++rep_.undone_by_reset;
      return;
    }
    Problem("robot " + std::to_string(a.robot_c) + " applied its half of " +
            synth::ToString(rules_.rule(a.rule), n_) + " but its peer never did");
  }

  // The labels must be what the robots held at that moment, the rule must
  // match them through those slots, and the labels written must be its.
  void CheckLabelsAndRule(const Application& a) {
    if (a.before_c != label_[a.robot_c]) {
      Problem("robot " + std::to_string(a.robot_c) + " held " + L(label_[a.robot_c]) + ", not " + L(a.before_c));
    }
    if (a.before_p != label_[a.robot_p]) {
      Problem("robot " + std::to_string(a.robot_p) + " held " + L(label_[a.robot_p]) + ", not " + L(a.before_p));
    }
    const synth::Rule& r = rules_.rule(a.rule);
    const synth::RelLabel rc = synth::Rel(label_[a.robot_c], a.slot_c, n_);
    const synth::RelLabel rp = synth::Rel(label_[a.robot_p], a.slot_p, n_);
    bool matches = false;
    for (const synth::Match& m : rules_.Find(r.kind, rc, rp)) matches |= m.rule == a.rule && m.swapped == a.swapped;
    if (!matches) {
      Problem(synth::ToString(r, n_) + " does not apply to " + synth::ToString(rc, n_) + " and " +
              synth::ToString(rp, n_));
    }
    const synth::Label want_c = synth::WriteBack(r.rhs[a.swapped ? 1 : 0], a.slot_c, n_);
    const synth::Label want_p = synth::WriteBack(r.rhs[a.swapped ? 0 : 1], a.slot_p, n_);
    if (a.after_c != want_c || a.after_p != want_p) {
      Problem("the labels written, " + L(a.after_c) + " and " + L(a.after_p) + ", are not the rule's " + L(want_c) +
              " and " + L(want_p));
    }
  }

  // A link joins two free connectors of separate sub-assemblies; an update
  // or unlink needs the bond between them.
  void CheckAndApplyBonds(const Application& a) {
    const int pc = Bond(a.robot_c, a.slot_c), pp = Bond(a.robot_p, a.slot_p);
    if (a.kind == AppKind::kLink) {
      if (pc >= 0 || pp >= 0) Problem("a link on a connector that is already bonded");
      if (Connected(a.robot_c, a.robot_p)) Problem("a link inside one sub-assembly");
      Bond(a.robot_c, a.slot_c) = a.robot_p;
      Bond(a.robot_p, a.slot_p) = a.robot_c;
      return;
    }
    if (pc != a.robot_p || pp != a.robot_c) Problem("no bond between these connectors");
    if (a.kind == AppKind::kUnlink) {
      Bond(a.robot_c, a.slot_c) = -1;
      Bond(a.robot_p, a.slot_p) = -1;
    }
  }

  // The ends may disagree only so long, and no robot is in two at once.
  void CheckTiming(const Application& a, size_t index) {
    if (a.t_p - a.t_c > bound_) {
      Problem("the two ends disagreed for " + std::to_string(a.t_p - a.t_c) + " s (bound " + std::to_string(bound_) +
              " s)");
    }
    const double from = std::min(a.t_c, a.t_p), to = std::max(a.t_c, a.t_p);
    for (int robot : {a.robot_c, a.robot_p}) {
      if (from < busy_[robot].until) {
        Problem("robot " + std::to_string(robot) + " is also in application " + std::to_string(busy_[robot].index) +
                " at that time");
      }
      if (to >= busy_[robot].until) busy_[robot] = {to, index};
    }
  }

  const History& h_;
  const synth::Ruleset& rules_;
  const int n_;
  const double bound_;
  std::vector<synth::Label> label_;
  std::vector<int> bond_;  // bond_[m * (N+1) + s] = partner module, or -1
  std::vector<Busy> busy_;
  size_t next_loss_ = 0, next_reset_ = 0;
  std::string at_;
  CheckReport rep_;
};

}  // namespace

CheckReport CheckHistory(const History& h, const synth::Ruleset& rules, double max_disagreement_s) {
  return Replay(h, rules, max_disagreement_s).Run();
}

}  // namespace flotilla::world
