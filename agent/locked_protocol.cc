// The locked protocol (agent/PROTOCOL.md, "The locked protocol"): a link
// or an unlink only between quiescent sub-assemblies, each locked by its
// root along its bonds first, so that no rule fires on a label an update
// has not reached. The Controller's methods for it, apart from the plain
// protocol (controller.cc).
#include <algorithm>

#include "agent/controller.h"

namespace flotilla::agent {

namespace {
constexpr size_t kEndedLocksKept = 64;
}  // namespace

void Controller::SetLockTimer(Purpose p, int tries, Effects& out) {
  lock_->tries = tries;
  lock_->timer = SetTimer(p, 0, RetryInterval(tries), out);
}

// Takes the lock of this robot's sub-assembly, as its root, for a link on
// `link_slot` or an unlink of `unlink_slot`: passed along every bond, each
// module answers once its subtree has.
void Controller::BeginLock(int link_slot, int unlink_slot, Effects& out) {
  Lock l;
  l.id = (static_cast<uint64_t>(id_) << 32) | next_lock_++;
  l.link_slot = link_slot;
  l.unlink_slot = unlink_slot;
  if (txn_) l.txn = txn_->id;  // the coordinator's, accepted by its peer
  // Every bond, the unlink's too: its accepted peer joins the lock.
  for (int s = 1; s <= n_; ++s) {
    if (ports_[s].state == Port::kBonded) l.children.insert(s);
  }
  l.awaiting = l.children;
  lock_ = l;
  for (int s : lock_->children) Send(s, LockMessage(MsgType::kLock, lock_->id), out);
  if (lock_->awaiting.empty()) {
    LockAnswered(out);
  } else {
    SetLockTimer(Purpose::kLockRetry, 1, out);
  }
}

void Controller::LockAnswered(Effects& out) {
  Lock& l = *lock_;
  l.timer = 0;
  if (l.parent != 0) {
    l.answered = true;
    Send(l.parent, LockMessage(l.failed ? MsgType::kLockFailed : MsgType::kLocked, l.id), out);
    return;
  }
  if (l.failed) {
    ++counters_.lock_failed;
    l.release = true;
    if (txn_ && txn_->coordinator && txn_->id == l.txn) {  // the accepted transaction is off
      Send(txn_->slot, {MsgType::kReject, txn_->kind, txn_->id, {}, 0, false, RejectReason::kAbort}, out);
      if (txn_->kind == TxnKind::kLink) Release(txn_->slot, out);
      ++counters_.aborted;
      held_accept_.reset();
      Finish(out);
      return;
    }
    if (held_offer_) {  // the participant's: the coordinator may let go at once
      Send(l.link_slot, {MsgType::kReject, TxnKind::kLink, held_offer_->txn, {}, 0, false, RejectReason::kBusy}, out);
    }
    if (l.link_slot && ports_[l.link_slot].state == Port::kContact) Release(l.link_slot, out);
    TryEndLock(out);
    return;
  }
  l.acquired = true;
  LockAcquired(out);
}

// The root's sub-assembly is locked and quiescent: its transaction may go.
void Controller::LockAcquired(Effects& out) {
  const int slot = lock_->link_slot ? lock_->link_slot : lock_->unlink_slot;
  const Port::State need = lock_->link_slot ? Port::kContact : Port::kBonded;
  if (ports_[slot].state != need) {  // the contact or the bond is gone meanwhile
    lock_->release = true;
    TryEndLock(out);
    return;
  }
  // What waited for the lock: the coordinator's peer's Accept, or the
  // participant's offer.
  if (held_accept_) {
    const Message m = *held_accept_;
    held_accept_.reset();
    OnMessage(slot, m, out);
  } else if (held_offer_) {
    const Message m = *held_offer_;
    held_offer_.reset();
    OnMessage(slot, m, out);
  }
}

// Ends this robot's part in its lock once it is released and idle (every
// update it had to pass on delivered), and passes the Unlock on.
void Controller::TryEndLock(Effects& out) {
  if (!lock_ || !lock_->release || !Idle()) return;
  const uint64_t id = lock_->id;
  for (int s : lock_->children) {
    if (ports_[s].state == Port::kBonded) unlocking_[s] = id;
  }
  ended_locks_.push_back(id);
  if (ended_locks_.size() > kEndedLocksKept) ended_locks_.pop_front();
  lock_.reset();
  held_offer_.reset();
  held_accept_.reset();
  unlock_tries_ = 1;
  SendUnlocks(out);
}

void Controller::SendUnlocks(Effects& out) {
  for (auto it = unlocking_.begin(); it != unlocking_.end();) {
    if (ports_[it->first].state != Port::kBonded) {
      it = unlocking_.erase(it);
      continue;
    }
    Send(it->first, LockMessage(MsgType::kUnlock, it->second), out);
    ++it;
  }
  unlock_timer_ = unlocking_.empty() ? 0 : SetTimer(Purpose::kUnlockRetry, 0, RetryInterval(unlock_tries_), out);
}

void Controller::OnLockMessage(int slot, const Message& m, Effects& out) {
  const bool ended = std::find(ended_locks_.begin(), ended_locks_.end(), m.txn) != ended_locks_.end();
  switch (m.type) {
    case MsgType::kLock: {
      if (lock_ && lock_->id == m.txn) {  // again: our answer was lost, or is on its way
        if (lock_->answered && lock_->parent == slot) {
          Send(slot, LockMessage(lock_->failed ? MsgType::kLockFailed : MsgType::kLocked, m.txn), out);
        }
        return;
      }
      if (std::find(refused_locks_.begin(), refused_locks_.end(), m.txn) != refused_locks_.end()) {
        Send(slot, LockMessage(MsgType::kLockFailed, m.txn), out);  // our answer was lost
        return;
      }
      if (ended || ports_[slot].state != Port::kBonded) return;  // a late copy
      // The accepted peer of the root's unlink joins while it waits for the
      // commit (that wait is the lock's own transaction).
      const bool unlink_peer = txn_ && txn_->kind == TxnKind::kUnlink && !txn_->coordinator &&
                               txn_->phase == Txn::kAccepted && txn_->slot == slot &&
                               ports_[slot].peer == (m.txn >> 32) && work_.empty() && backoff_.empty() &&
                               unlocking_.empty();
      if (lock_ || !(Idle() || unlink_peer)) {
        Send(slot, LockMessage(MsgType::kLockFailed, m.txn), out);
        refused_locks_.push_back(m.txn);  // never to be taken later
        if (refused_locks_.size() > kEndedLocksKept) refused_locks_.pop_front();
        return;
      }
      Lock l;
      l.id = m.txn;
      l.parent = slot;
      for (int s = 1; s <= n_; ++s) {
        if (s != slot && ports_[s].state == Port::kBonded) l.children.insert(s);
      }
      l.awaiting = l.children;
      lock_ = l;
      for (int s : lock_->children) Send(s, LockMessage(MsgType::kLock, m.txn), out);
      if (lock_->awaiting.empty()) {
        LockAnswered(out);
      } else {
        SetLockTimer(Purpose::kLockRetry, 1, out);
      }
      return;
    }
    case MsgType::kLocked:
    case MsgType::kLockFailed:
      if (!lock_ || lock_->id != m.txn || !lock_->awaiting.erase(slot)) return;
      lock_->failed |= m.type == MsgType::kLockFailed;
      if (lock_->awaiting.empty()) LockAnswered(out);
      return;
    case MsgType::kUnlock:
      Send(slot, LockMessage(MsgType::kUnlocked, m.txn), out);
      if (lock_ && lock_->id == m.txn) {
        if (lock_->parent == slot) {
          lock_->release = true;
          TryEndLock(out);
        }
      } else if (!ended) {  // overtook its Lock: that one must not be taken
        ended_locks_.push_back(m.txn);
        if (ended_locks_.size() > kEndedLocksKept) ended_locks_.pop_front();
      }
      return;
    case MsgType::kUnlocked: {
      auto it = unlocking_.find(slot);
      if (it != unlocking_.end() && it->second == m.txn) unlocking_.erase(it);
      return;
    }
    default: return;
  }
}

// The locked protocol's admission of an offer (OnOffer): a copy of the link
// offer our lock is being taken for is held; inside a lock only its own
// updates (and those across the link being made) are taken; a link that a
// rule allows makes a free, quiescent robot lock its sub-assembly before it
// answers. True when the offer was handled here.
bool Controller::AdmitLockedOffer(int slot, const Message& m, Effects& out) {
  const bool ours = lock_ && lock_->parent == 0 && lock_->link_slot == slot && m.kind == TxnKind::kLink;
  if (ours && !lock_->acquired) {  // a copy, while we lock
    held_offer_ = m;
    return true;
  }
  const bool refused =
      lock_ && !ours && (m.kind != TxnKind::kUpdate || (lock_->id != m.lock && slot != lock_->link_slot));
  if (refused) {
    ++counters_.busy_rejects;
    Reject(slot, m, RejectReason::kBusy, out);
    return true;
  }
  if (m.kind != TxnKind::kLink || ours || txn_) return false;
  if (rules_.Find(synth::RuleKind::kLink, m.label, synth::Rel(label_, slot, n_)).empty()) {
    Reject(slot, m, RejectReason::kNoRule, out);
    return true;
  }
  if (!Idle()) {
    ++counters_.busy_rejects;
    Reject(slot, m, RejectReason::kBusy, out);
    return true;
  }
  held_offer_ = m;
  BeginLock(slot, 0, out);
  return true;
}

// The locked protocol's admission of an accept (OnAccept): a link's or an
// unlink's commit waits for our own lock, taken once our labels are
// quiescent (or the transaction is given up). True when handled here.
bool Controller::AdmitLockedAccept(int slot, const Message& m, Effects& out) {
  if (txn_->kind == TxnKind::kUpdate || (lock_ && lock_->acquired && lock_->txn == txn_->id)) return false;
  if (!lock_) {
    if (!work_.empty() || !backoff_.empty() || !unlocking_.empty()) {  // not quiescent: give up
      Send(slot, {MsgType::kReject, txn_->kind, txn_->id, {}, 0, false, RejectReason::kAbort}, out);
      if (txn_->kind == TxnKind::kLink) Release(slot, out);
      ++counters_.aborted;
      ++counters_.lock_failed;
      Finish(out);
      return true;
    }
    held_accept_ = m;
    BeginLock(txn_->kind == TxnKind::kLink ? slot : 0, txn_->kind == TxnKind::kUnlink ? slot : 0, out);
  } else if (!lock_->acquired && lock_->txn == txn_->id) {
    held_accept_ = m;  // a copy, while we lock
  }
  return true;
}

// Children that have not answered a Lock: ask again, or take them for not
// quiescent.
void Controller::OnLockRetryTimer(uint64_t id, Effects& out) {
  if (!lock_ || lock_->timer != id || lock_->awaiting.empty()) return;
  if (lock_->tries >= o_.max_commit_tries) {  // silent children: taken for not quiescent
    lock_->failed = true;
    lock_->awaiting.clear();
    LockAnswered(out);
    return;
  }
  for (int s : lock_->awaiting) Send(s, LockMessage(MsgType::kLock, lock_->id), out);
  SetLockTimer(Purpose::kLockRetry, lock_->tries + 1, out);
}

// Children that have not acknowledged an Unlock: say it again, or take them
// for dead.
void Controller::OnUnlockRetryTimer(uint64_t id, Effects& out) {
  if (id != unlock_timer_) return;
  unlock_timer_ = 0;
  if (++unlock_tries_ > o_.max_commit_tries) {
    // A child that never acknowledges is taken for dead, as in doubt: its
    // bond goes, and the fragment starts again (OnReleased).
    for (const auto& [s, lock] : unlocking_) {
      if (ports_[s].state == Port::kBonded) Release(s, out);
      ++counters_.timeout_releases;
    }
    unlocking_.clear();
    return;
  }
  SendUnlocks(out);
}

}  // namespace flotilla::agent
