#include "world/run_recorder.h"

#include <algorithm>

#include "world/update_due.h"

namespace flotilla::world {

RunRecorder::RunRecorder(const synth::Ruleset& rules, int modules, bool record_history)
    : rules_(rules), n_(rules.connectors()), modules_(modules), record_(record_history), labels_(modules) {}

bool RunRecorder::UpdateDue(int m, synth::Label as, const Assemblies& a) const {
  return world::UpdateDue(rules_, a, m, [&](int v) { return v == m ? as : labels_[v]; });
}

void RunRecorder::OnApplied(int robot, int peer, const agent::Effects::Applied& ap, double t, const Assemblies& as) {
  ++halves_;
  if (ap.coordinator && ap.kind == agent::TxnKind::kLink &&
      (UpdateDue(robot, ap.before, as) || (peer >= 0 && UpdateDue(peer, labels_[peer], as)))) {
    ++stale_firings_;
  }
  labels_[robot] = ap.after;
  if (!record_) return;
  // The halves are paired by transaction id, whichever comes first (over a
  // bus the participant's report can overtake the coordinator's).
  auto it = txn_index_.find(ap.txn);
  if (it == txn_index_.end()) {
    txn_index_[ap.txn] = history_.size();
    history_.emplace_back();
    Application& a = history_.back();
    a.txn = ap.txn;
    a.kind = static_cast<AppKind>(ap.kind);
    a.rule = ap.rule;
    a.swapped = ap.swapped;
    Fill(a, robot, ap, t);
    return;
  }
  Fill(history_[it->second], robot, ap, t);
  txn_index_.erase(it);
}

void RunRecorder::Fill(Application& a, int robot, const agent::Effects::Applied& ap, double t) {
  if (ap.coordinator) {
    a.robot_c = robot;
    a.slot_c = ap.slot;
    a.before_c = ap.before;
    a.after_c = ap.after;
    a.t_c = t;
  } else {
    a.robot_p = robot;
    a.slot_p = ap.slot;
    a.before_p = ap.before;
    a.after_p = ap.after;
    a.t_p = t;
  }
}

void RunRecorder::OnBondLost(double t, int a, int sa, int b, int sb) {
  ++bonds_lost_;
  if (record_) losses_.push_back({t, a, sa, b, sb});
}

void RunRecorder::OnReset(double t, int robot) {
  ++resets_;
  labels_[robot] = synth::Label{};
  if (record_) resets_list_.push_back({t, robot});
}

void RunRecorder::OnDeath(double t, int robot) {
  if (record_) deaths_.push_back({t, robot});
}

void RunRecorder::OnIntervention(double t, int index, const agent::Intervention& what) {
  if (record_) interventions_.push_back({t, index, what});
}

History RunRecorder::TakeHistory() {
  // A participant half whose coordinator half never came stands alone, as
  // the history's format has it: in the coordinator's place, peer missing.
  for (Application& a : history_) {
    if (a.robot_c >= 0) continue;
    a.robot_c = a.robot_p;
    a.slot_c = a.slot_p;
    a.before_c = a.before_p;
    a.after_c = a.after_p;
    a.t_c = a.t_p;
    a.robot_p = -1;
    a.t_p = -1;
  }
  History h;
  h.modules = modules_;
  h.applications = std::move(history_);
  h.losses = std::move(losses_);
  // Over a bus, robots' reports arrive in any order.
  std::stable_sort(resets_list_.begin(), resets_list_.end(),
                   [](const LabelReset& x, const LabelReset& y) { return x.t < y.t; });
  h.resets = std::move(resets_list_);
  h.deaths = std::move(deaths_);
  h.interventions = std::move(interventions_);
  txn_index_.clear();
  return h;
}

}  // namespace flotilla::world
