#include "world/run_recorder.h"

namespace flotilla::world {

RunRecorder::RunRecorder(const synth::Ruleset& rules, int modules, bool record_history)
    : rules_(rules), n_(rules.connectors()), modules_(modules), record_(record_history), labels_(modules) {}

bool RunRecorder::UpdateDue(int m, synth::Label as, const Assemblies& a) const {
  for (int v : a.members(a.component(m))) {
    for (int s = 1; s <= n_; ++s) {
      const int p = a.partner(v, s);
      if (p < v) continue;
      const synth::Label lv = v == m ? as : labels_[v], lp = p == m ? as : labels_[p];
      if (!rules_.Find(synth::RuleKind::kUpdate, synth::Rel(lv, s, n_), synth::Rel(lp, a.partner_slot(v, s), n_))
               .empty()) {
        return true;
      }
    }
  }
  return false;
}

Application RunRecorder::FirstHalf(int robot, const agent::Effects::Applied& ap, double t) const {
  Application a;
  a.txn = ap.txn;
  a.kind = static_cast<AppKind>(ap.kind);
  a.rule = ap.rule;
  a.swapped = ap.swapped;
  a.robot_c = robot;
  a.slot_c = ap.slot;
  a.before_c = ap.before;
  a.after_c = ap.after;
  a.t_c = t;
  return a;
}

void RunRecorder::OnApplied(int robot, int peer, const agent::Effects::Applied& ap, double t, const Assemblies& as) {
  ++halves_;
  if (ap.coordinator) {
    if (ap.kind == agent::TxnKind::kLink &&
        (UpdateDue(robot, ap.before, as) || (peer >= 0 && UpdateDue(peer, labels_[peer], as)))) {
      ++stale_firings_;
    }
    labels_[robot] = ap.after;
    if (!record_) return;
    txn_index_[ap.txn] = history_.size();
    history_.push_back(FirstHalf(robot, ap, t));
    return;
  }
  labels_[robot] = ap.after;
  if (!record_) return;
  auto it = txn_index_.find(ap.txn);
  if (it == txn_index_.end()) {  // a participant half with no coordinator half
    history_.push_back(FirstHalf(robot, ap, t));
    return;
  }
  Application& a = history_[it->second];
  a.robot_p = robot;
  a.slot_p = ap.slot;
  a.before_p = ap.before;
  a.after_p = ap.after;
  a.t_p = t;
  txn_index_.erase(it);
}

void RunRecorder::OnBondLost(double t, int a, int sa, int b, int sb) {
  ++bonds_lost_;
  if (record_) losses_.push_back({t, a, sa, b, sb});
}

History RunRecorder::TakeHistory() {
  History h;
  h.modules = modules_;
  h.applications = std::move(history_);
  h.losses = std::move(losses_);
  txn_index_.clear();
  return h;
}

}  // namespace flotilla::world
