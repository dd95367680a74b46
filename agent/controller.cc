#include "agent/controller.h"

#include <algorithm>
#include <cmath>

namespace flotilla::agent {

Message Controller::LockMessage(MsgType type, uint64_t lock) {
  return {type, TxnKind::kLink, lock, {}, 0, false, RejectReason::kBusy, 0};
}

Controller::Controller(uint32_t id, const synth::Ruleset& rules, const ControllerOptions& options, uint64_t seed)
    : id_(id), rules_(rules), o_(options), n_(rules.connectors()), rng_(seed, id), ports_(rules.connectors() + 1) {}

synth::RuleKind Controller::RuleKindOf(TxnKind k) const {
  switch (k) {
    case TxnKind::kLink: return synth::RuleKind::kLink;
    case TxnKind::kUpdate: return synth::RuleKind::kUpdate;
    case TxnKind::kUnlink: return synth::RuleKind::kUnlink;
  }
  return synth::RuleKind::kLink;
}

uint64_t Controller::SetTimer(Purpose p, int slot, double delay, Effects& out) {
  const uint64_t id = next_timer_++;
  timers_[id] = {p, slot};
  out.timers.push_back({id, delay});
  return id;
}

void Controller::Release(int slot, Effects& out) {
  out.latches.push_back({slot, false});
  // A contact given up is over for this robot, whatever the world does with
  // it in the meantime: an offer that comes late over it must not be taken,
  // or both robots would apply a link whose latch the world then releases
  // (on our word), leaving them with the labels of a bond that is not there.
  if (ports_[slot].state == Port::kContact) {
    ports_[slot].state = Port::kFree;
    if (lock_ && lock_->parent == 0 && lock_->link_slot == slot) lock_->release = true;  // the link is off
  }
}

double Controller::RetryInterval(int tries) const {
  // Quick retries first (a lost message on a fast link), then doubling (a
  // slow link): after 8 offers about 17 retry intervals have passed.
  return std::min(o_.retry_max_s, o_.retry_s * std::ldexp(1.0, std::clamp(tries - 4, 0, 30)));
}

void Controller::StartUnlinkClock(int slot, Effects& out) {
  Port& p = ports_[slot];
  if (o_.unlink_rate_hz <= 0 || id_ > p.peer) return;  // the lower id keeps the bond's clock
  const double wait = -std::log(1.0 - rng_.Uniform()) / o_.unlink_rate_hz;
  p.unlink_timer = SetTimer(Purpose::kUnlink, slot, wait, out);
}

void Controller::OnContact(int slot, uint32_t peer, int /*peer_slot*/, Effects& out) {
  Port& p = ports_[slot];
  p = Port{};
  p.state = Port::kContact;
  p.peer = peer;
  if (o_.locked) {
    // One link or unlink at a time in a sub-assembly, and only a quiescent
    // one: a robot that is locked or still has work refuses the contact.
    // The offer goes first, unlocked: most contacts match no rule, and only
    // one that does is worth locking two sub-assemblies for.
    if (lock_ || !Idle()) {
      Release(slot, out);
      ++counters_.lock_failed;
      return;
    }
  }
  if (id_ < peer) {  // the lower id coordinates the link
    work_.push_back({TxnKind::kLink, slot});
    TryStartWork(out);
  } else {
    p.contact_timer = SetTimer(Purpose::kContact, slot, o_.contact_timeout_s, out);
  }
}

void Controller::Start(TxnKind kind, int slot, Effects& out) {
  Txn t{};
  t.id = (static_cast<uint64_t>(id_) << 32) | next_txn_++;
  t.kind = kind;
  t.slot = slot;
  t.coordinator = true;
  t.phase = Txn::kOffered;
  const synth::RelLabel mine = synth::Rel(label_, slot, n_);
  t.last = {MsgType::kOffer, kind, t.id, mine, 0, false, RejectReason::kBusy, lock_ ? lock_->id : 0};
  txn_ = t;
  if (o_.test_apply_without_acceptance && kind == TxnKind::kLink) {
    // Broken on purpose: take the first link rule with our label on one side
    // and apply our half now, without waiting for the peer.
    for (uint32_t i = 0; i < rules_.rules().size(); ++i) {
      const synth::Rule& r = rules_.rule(i);
      if (r.kind != synth::RuleKind::kLink || (r.lhs[0] != mine && r.lhs[1] != mine)) continue;
      txn_->rule = i;
      txn_->swapped = r.lhs[0] != mine;
      txn_->applied_early = true;
      ApplyHalf(true, out);
      break;
    }
  }
  ++counters_.offers;
  Send(slot, txn_->last, out);
  txn_->timer = SetTimer(Purpose::kRetry, slot, o_.retry_s, out);
}

void Controller::TryStartWork(Effects& out) {
  while (!txn_ && !work_.empty()) {
    const Work w = work_.front();
    work_.pop_front();
    if (w.kind == TxnKind::kUpdate) update_pending_.erase(w.slot);
    const Port::State need = w.kind == TxnKind::kLink ? Port::kContact : Port::kBonded;
    if (ports_[w.slot].state != need) continue;
    Start(w.kind, w.slot, out);
  }
  TryEndLock(out);
}

void Controller::QueueUpdates(int except_slot) {
  for (int s = 1; s <= n_; ++s) {
    if (s == except_slot || ports_[s].state != Port::kBonded) continue;
    if (update_pending_.insert(s).second) work_.push_back({TxnKind::kUpdate, s});
  }
}

void Controller::Finish(Effects& out) {
  const uint64_t done = txn_ ? txn_->id : 0;
  txn_.reset();
  if (lock_ && lock_->parent == 0 && done != 0 && lock_->txn == done) lock_->release = true;
  TryStartWork(out);
}

// Applies this robot's half of the transaction's rule.
void Controller::ApplyHalf(bool coordinator, Effects& out) {
  Txn& t = *txn_;
  const synth::Rule& r = rules_.rule(t.rule);
  const bool x_side = coordinator;  // the coordinator is x of the match
  const synth::RelLabel mine = r.rhs[(t.swapped ? 1 : 0) ^ (x_side ? 0 : 1)];
  const synth::Label before = label_;
  label_ = synth::WriteBack(mine, t.slot, n_);
  out.applied.push_back({t.id, t.kind, t.rule, t.swapped, coordinator, t.slot, before, label_});
  ++counters_.committed;
  Port& p = ports_[t.slot];
  if (t.kind == TxnKind::kLink) {
    p.state = Port::kBonded;
    p.contact_timer = 0;
    out.latches.push_back({t.slot, true});
    StartUnlinkClock(t.slot, out);
  } else if (t.kind == TxnKind::kUnlink) {
    p.state = Port::kFree;
    p.unlink_timer = 0;
  }
}

// One handler per message; the locked protocol's own messages, and its
// admission of offers and accepts, live in locked_protocol.cc.
void Controller::OnMessage(int slot, const Message& m, Effects& out) {
  if (m.type >= MsgType::kLock) {
    if (o_.locked) OnLockMessage(slot, m, out);
    return;
  }
  const bool mine = txn_ && txn_->id == m.txn && txn_->slot == slot;
  switch (m.type) {
    case MsgType::kOffer: return OnOffer(slot, m, mine, out);
    case MsgType::kAccept: return OnAccept(slot, m, mine, out);
    case MsgType::kReject: return OnReject(slot, m, mine, out);
    case MsgType::kCommit: return OnCommit(slot, m, mine, out);
    case MsgType::kDone:
      if (mine && txn_->coordinator && txn_->phase == Txn::kCommitted) Finish(out);
      return;
    default: return;  // the locked protocol's, handled above
  }
}

void Controller::Reject(int slot, const Message& m, RejectReason why, Effects& out) {
  Send(slot, {MsgType::kReject, m.kind, m.txn, {}, 0, false, why}, out);
}

// A peer offers a transaction over `slot`: accept it if a rule allows it
// (and it fires), otherwise say why not.
void Controller::OnOffer(int slot, const Message& m, bool mine, Effects& out) {
  Port& port = ports_[slot];
  if (mine && !txn_->coordinator) {  // our Accept was lost: say it again
    Send(slot, txn_->last, out);
    return;
  }
  if (port.last_done == m.txn) return;  // finished already
  const Port::State need = m.kind == TxnKind::kLink ? Port::kContact : Port::kBonded;
  if (port.state != need) return;  // the latch this offer is about is gone
  // The coordinator releases a rejected link's latch (and, if it went
  // silent, our contact timer does).
  if (o_.locked && AdmitLockedOffer(slot, m, out)) return;
  if (txn_) {
    ++counters_.busy_rejects;
    Reject(slot, m, RejectReason::kBusy, out);
    return;
  }
  const auto matches = rules_.Find(RuleKindOf(m.kind), m.label, synth::Rel(label_, slot, n_));
  if (matches.empty()) {
    Reject(slot, m, RejectReason::kNoRule, out);
    return;
  }
  const synth::Match pick = matches[rng_.Below(static_cast<uint32_t>(matches.size()))];
  const double p = rules_.rule(pick.rule).p.value_or(m.kind == TxnKind::kUnlink ? o_.p_rev : 1.0);
  if (!rng_.Bernoulli(p)) {
    Reject(slot, m, RejectReason::kDeclined, out);
    return;
  }
  Txn t{};
  t.id = m.txn;
  t.kind = m.kind;
  t.slot = slot;
  t.coordinator = false;
  t.phase = Txn::kAccepted;
  t.rule = pick.rule;
  t.swapped = pick.swapped;
  t.last = {MsgType::kAccept, m.kind, m.txn, synth::Rel(label_, slot, n_), pick.rule, pick.swapped,
            RejectReason::kBusy};
  txn_ = t;
  if (lock_ && lock_->parent == 0 && m.kind == TxnKind::kLink) lock_->txn = m.txn;
  port.contact_timer = 0;
  Send(slot, t.last, out);
  txn_->timer = SetTimer(Purpose::kRetry, slot, o_.retry_s, out);
}

// The peer accepted our offer: commit, if the rule it names is still ours.
void Controller::OnAccept(int slot, const Message& m, bool mine, Effects& out) {
  if (!mine || !txn_->coordinator) {
    // An accept of an offer of ours that is over (a retransmitted offer
    // reached a peer after we gave up on it): let the peer go.
    if ((m.txn >> 32) == id_) Send(slot, {MsgType::kReject, m.kind, m.txn, {}, 0, false, RejectReason::kAbort}, out);
    return;
  }
  if (txn_->phase == Txn::Phase::kCommitted) {  // our Commit was lost
    Send(slot, txn_->last, out);
    return;
  }
  if (o_.locked && AdmitLockedAccept(slot, m, out)) return;
  // Locked since the offer (plain) or since the lock (locked), so our
  // label is the one the rule needs; the participant is locked since it
  // accepted.
  bool valid = false;
  for (const synth::Match& mt : rules_.Find(RuleKindOf(txn_->kind), synth::Rel(label_, slot, n_), m.label)) {
    valid |= mt.rule == m.rule && mt.swapped == m.swapped;
  }
  if (!valid && !txn_->applied_early) {
    Send(slot, {MsgType::kReject, txn_->kind, txn_->id, {}, 0, false, RejectReason::kAbort}, out);
    if (txn_->kind == TxnKind::kLink) Release(slot, out);
    ++counters_.aborted;
    Finish(out);
    return;
  }
  txn_->rule = m.rule;
  txn_->swapped = m.swapped;
  if (!txn_->applied_early) ApplyHalf(true, out);
  txn_->phase = Txn::kCommitted;
  txn_->tries = 1;
  txn_->last = {MsgType::kCommit, txn_->kind, txn_->id, {}, m.rule, m.swapped, RejectReason::kBusy};
  Send(slot, txn_->last, out);
  txn_->timer = SetTimer(Purpose::kRetry, slot, o_.retry_s, out);
  QueueUpdates(txn_->kind == TxnKind::kUnlink ? slot : -1);
}

// The peer refused our offer (or gave it up): the transaction ends.
void Controller::OnReject(int slot, const Message& m, bool mine, Effects& out) {
  if (!mine || txn_->phase == Txn::kCommitted) return;
  if (txn_->kind == TxnKind::kLink) Release(slot, out);
  if (txn_->coordinator && txn_->kind == TxnKind::kUpdate && m.reason == RejectReason::kBusy) {
    // The neighbour is busy; the check is still due. Try again a little later.
    SetTimer(Purpose::kBackoff, slot, o_.backoff_s * rng_.Uniform(), out);
    backoff_.insert(slot);
  }
  if (m.reason == RejectReason::kBusy || m.reason == RejectReason::kAbort) {
    ++counters_.aborted;
  } else {
    ++counters_.no_rule;
  }
  Finish(out);
}

// The coordinator committed: apply our half and say Done (again, to a
// Commit repeated after we finished).
void Controller::OnCommit(int slot, const Message& m, bool mine, Effects& out) {
  Port& port = ports_[slot];
  if (mine && !txn_->coordinator && txn_->phase == Txn::kAccepted) {
    ApplyHalf(false, out);
    if (txn_->kind == TxnKind::kUnlink) Release(slot, out);  // the participant lets go last
    if (txn_->kind == TxnKind::kUnlink && lock_ && lock_->parent == slot) {
      lock_->parent = 0;  // cut off from the root: this part's lock is ours to end
      lock_->release = true;
    }
    const TxnKind kind = txn_->kind;
    Send(slot, {MsgType::kDone, kind, m.txn, {}, 0, false, RejectReason::kBusy}, out);
    port.last_done = m.txn;
    QueueUpdates(slot);  // the coordinator checks this bond itself
    Finish(out);
  } else if (port.last_done == m.txn) {
    Send(slot, {MsgType::kDone, m.kind, m.txn, {}, 0, false, RejectReason::kBusy}, out);
  }
}

void Controller::OnTimer(uint64_t id, Effects& out) {
  auto it = timers_.find(id);
  if (it == timers_.end()) return;
  const TimerInfo info = it->second;
  timers_.erase(it);
  Port& port = ports_[info.slot];
  switch (info.purpose) {
    case Purpose::kRetry: return OnRetryTimer(id, out);
    case Purpose::kContact:
      if (port.state == Port::kContact && port.contact_timer == id && !(txn_ && txn_->slot == info.slot)) {
        Release(info.slot, out);
        ++counters_.aborted;
        TryEndLock(out);
      }
      return;
    case Purpose::kUnlink:
      if (port.state != Port::kBonded || port.unlink_timer != id) return;
      // Busy (locked protocol: not quiescent): this tick is thinned out.
      if (o_.locked ? !lock_ && Idle() : !txn_) work_.push_back({TxnKind::kUnlink, info.slot});
      StartUnlinkClock(info.slot, out);
      TryStartWork(out);
      return;
    case Purpose::kBackoff:
      backoff_.erase(info.slot);
      if (port.state == Port::kBonded && update_pending_.insert(info.slot).second) {
        work_.push_back({TxnKind::kUpdate, info.slot});
      }
      TryStartWork(out);
      return;
    case Purpose::kLockRetry: return OnLockRetryTimer(id, out);
    case Purpose::kUnlockRetry: return OnUnlockRetryTimer(id, out);
  }
}
// Our transaction's message went unanswered: say it again, or, past the
// tries allowed, give the transaction up.
void Controller::OnRetryTimer(uint64_t id, Effects& out) {
  if (!txn_ || txn_->timer != id) return;
  // A locked link's or unlink's peer answers once the locks are taken.
  const bool patient = txn_->phase != Txn::kOffered || (o_.locked && txn_->kind != TxnKind::kUpdate);
  if (txn_->tries < (patient ? o_.max_commit_tries : o_.max_tries)) {
    ++txn_->tries;
    Send(txn_->slot, txn_->last, out);
    txn_->timer = SetTimer(Purpose::kRetry, txn_->slot, RetryInterval(txn_->tries), out);
    return;
  }
  // The peer went silent.
  if (txn_->phase == Txn::kOffered) {
    if (txn_->kind == TxnKind::kLink) Release(txn_->slot, out);
    // Nothing was applied and the bond's update is still due: a peer
    // starved of CPU (or a long burst of loss) must not leave its label
    // stale for good. A dead peer's latch is released by the world,
    // which ends this.
    if (txn_->kind == TxnKind::kUpdate) {
      SetTimer(Purpose::kBackoff, txn_->slot, o_.backoff_s * rng_.Uniform(), out);
      backoff_.insert(txn_->slot);
    }
    ++counters_.aborted;
  } else {
    Release(txn_->slot, out);
    ++counters_.timeout_releases;
    if (txn_->phase == Txn::kAccepted) ++counters_.aborted;
  }
  Finish(out);
}


void Controller::OnReleased(int slot, Effects& out) {
  Port& port = ports_[slot];
  const bool lost = port.state == Port::kBonded;  // an unlink frees its port before the release
  if (port.state == Port::kContact && lock_ && lock_->parent == 0 && lock_->link_slot == slot) {
    lock_->release = true;  // the contact is over
  }
  port = Port{};
  if (txn_ && txn_->slot == slot) {
    // A lock's own transaction ends here when its latch goes first (the
    // participant of an unlink lets go before its Done arrives).
    if (lock_ && lock_->parent == 0 && lock_->txn == txn_->id) lock_->release = true;
    if (txn_->phase == Txn::kCommitted && txn_->kind != TxnKind::kUnlink) {
      ++counters_.lost_latches;  // our half is applied, the peer's may not be
    } else if (txn_->phase != Txn::kCommitted) {
      ++counters_.aborted;
    }
    txn_.reset();
  }
  if (lost) {
    if (txn_) {  // on another bond, which goes too
      if (txn_->phase != Txn::kCommitted) ++counters_.aborted;
      txn_.reset();
    }
    for (int s = 1; s <= n_; ++s) {
      if (ports_[s].state != Port::kBonded) continue;
      out.latches.push_back({s, false});
      ports_[s] = Port{};  // its release, when it comes, is no loss of ours
    }
    // Every lock of the fragment goes with it: its modules all start again.
    lock_.reset();
    held_offer_.reset();
    held_accept_.reset();
    unlocking_.clear();
    backoff_.clear();
    if (label_ != synth::Label{}) {
      out.resets.push_back({label_});
      label_ = synth::Label{};
      ++counters_.resets;
    }
  }
  TryStartWork(out);
}

}  // namespace flotilla::agent
