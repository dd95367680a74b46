// The robot controller core: a transport-free, clock-free state machine that
// runs the two-party rule transactions of agent/PROTOCOL.md. Events go in
// (contact, release, message, timer); effects come out (messages to send on
// a connector, latch decisions, timers to set, halves of rules applied). The
// same core runs in the in-process simulation and in the flotilla-agent
// process. One controller per robot; not thread-safe.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <set>
#include <unordered_map>
#include <vector>

#include "agent/rng.h"
#include "synth/ruleset.h"

namespace flotilla::agent {

enum class TxnKind : uint8_t { kLink, kUpdate, kUnlink };
// kLock .. kUnlocked: the locked protocol's (ControllerOptions::locked);
// their `txn` is the lock's id.
enum class MsgType : uint8_t { kOffer, kAccept, kReject, kCommit, kDone, kLock, kLocked, kLockFailed, kUnlock, kUnlocked };
enum class RejectReason : uint8_t { kBusy, kNoRule, kDeclined, kAbort };

// What crosses a latched connector.
struct Message {
  MsgType type = MsgType::kOffer;
  TxnKind kind = TxnKind::kLink;
  uint64_t txn = 0;
  synth::RelLabel label;  // Offer: the coordinator's label across the connector; Accept: the participant's
  uint32_t rule = 0;      // Accept: the rule chosen
  bool swapped = false;   // Accept: its orientation, the coordinator taken as x
  RejectReason reason = RejectReason::kBusy;
  uint64_t lock = 0;      // Offer (locked protocol): the lock its sender holds, 0 for none
};

struct ControllerOptions {
  double retry_s = 0.5;           // retransmission interval of every wait; after 4 tries it doubles
  double retry_max_s = 8;         // ... up to this (so that slow links are waited for, fast ones not)
  int max_tries = 8;              // offers sent before giving up on a silent peer
  // Accepts and commits sent before giving up: a half may already be applied,
  // so the in-doubt phases wait longer (a silent peer is dead; the world also
  // notices through liveliness). The schedule of these tries bounds how long
  // the two ends of a bond can disagree.
  int max_commit_tries = 40;
  double contact_timeout_s = 30;  // a participant waits this long for the offer after a contact
  double unlink_rate_hz = 0;      // Poisson rate of unlink attempts per bond (the lower id keeps it)
  double p_rev = 0.01;            // probability of an unlink rule without its own p
  double backoff_s = 0.1;         // a busy-rejected update is retried after up to this long
  // The locked protocol (agent/PROTOCOL.md "The locked protocol"): a link or
  // an unlink goes ahead only once each sub-assembly it touches is locked
  // and quiescent (every update delivered), so that no rule fires on a
  // label an update has not reached yet, whatever the link's delay.
  bool locked = false;
  // TEST HOOK: a deliberately broken coordinator that applies its half of a
  // link before the participant has accepted. For checker tests only.
  bool test_apply_without_acceptance = false;
};

// Effects of one event, in the order they were produced.
struct Effects {
  struct Send {
    int slot;
    Message msg;
  };
  struct Latch {
    int slot;
    bool keep;
  };
  struct Timer {
    uint64_t id;
    double delay_s;
  };
  // One robot's half of a committed rule application.
  struct Applied {
    uint64_t txn;
    TxnKind kind;
    uint32_t rule;
    bool swapped;  // the coordinator matched lhs[1]
    bool coordinator;
    int slot;
    synth::Label before, after;
  };
  // The robot went back to the initial label without a rule (a bond was
  // lost: see Controller::OnReleased); the history records it.
  struct Reset {
    synth::Label before;
  };
  std::vector<Send> sends;
  std::vector<Latch> latches;
  std::vector<Timer> timers;
  std::vector<Applied> applied;
  std::vector<Reset> resets;
  void Clear() {
    sends.clear();
    latches.clear();
    timers.clear();
    applied.clear();
    resets.clear();
  }
};

struct ControllerCounters {
  uint64_t offers = 0;             // transactions started as coordinator
  uint64_t committed = 0;          // halves applied
  uint64_t aborted = 0;            // transactions cut short (busy peer, timeout, lost latch)
  uint64_t no_rule = 0;            // offers that found no rule to apply (or declined by p)
  uint64_t busy_rejects = 0;       // offers refused because this robot was busy
  uint64_t timeout_releases = 0;   // latches given up because the peer went silent
  uint64_t lost_latches = 0;       // latches released while a committed half waited for the other
  uint64_t resets = 0;             // back to the initial label after a bond was lost without a rule
  uint64_t lock_failed = 0;        // locked protocol: links and unlinks given up, their sub-assembly not quiescent
};

class Controller {
 public:
  Controller(uint32_t id, const synth::Ruleset& rules, const ControllerOptions& options, uint64_t seed);

  // The world latched `slot` to `peer_slot` of robot `peer`.
  void OnContact(int slot, uint32_t peer, int peer_slot, Effects& out);
  // The world released the latch at `slot`. A bond lost without an unlink
  // rule (its peer died, a latch given up in doubt, a link the world could
  // not keep) leaves labels that describe a structure that is no longer
  // there, on which rules would build wrong structures: the robot lets go
  // of its other bonds and takes the initial label again, and its
  // neighbours, losing their bonds to it, do the same, so the fragment goes
  // back to free modules that can assemble anew.
  void OnReleased(int slot, Effects& out);
  void OnMessage(int slot, const Message& m, Effects& out);
  void OnTimer(uint64_t id, Effects& out);

  uint32_t id() const { return id_; }
  synth::Label label() const { return label_; }
  bool busy() const { return txn_.has_value(); }
  bool locked() const { return lock_.has_value(); }  // the locked protocol: in a lock of its sub-assembly
  bool bonded(int slot) const { return ports_[slot].state == Port::kBonded; }
  const ControllerCounters& counters() const { return counters_; }

 private:
  struct Port {
    enum State { kFree, kContact, kBonded } state = kFree;
    uint32_t peer = 0;
    uint64_t unlink_timer = 0;
    uint64_t contact_timer = 0;
    uint64_t last_done = 0;  // the last transaction completed here as participant
  };
  struct Txn {
    uint64_t id;
    TxnKind kind;
    int slot;
    bool coordinator;
    enum Phase { kOffered, kAccepted, kCommitted } phase;
    int tries = 1;
    uint64_t timer = 0;
    uint32_t rule = 0;
    bool swapped = false;
    bool applied_early = false;  // test hook
    Message last;                // what to retransmit
  };
  // Locked protocol: this robot's part in one lock of its sub-assembly, a
  // tree rooted at the robot that takes it for a link or an unlink.
  struct Lock {
    uint64_t id = 0;
    int parent = 0;           // the slot towards the root; 0 at the root
    int link_slot = 0;        // root of a link: the contact (its peer's updates cross it)
    int unlink_slot = 0;      // root of an unlink: the bond to cut (its peer is locked too)
    uint64_t txn = 0;         // root: the transaction it was taken for
    std::set<int> children;   // slots it was passed on to
    std::set<int> awaiting;   // children that have not answered
    bool failed = false;      // a module of the subtree was not quiescent
    bool acquired = false;    // root: every module answered locked
    bool answered = false;    // (not the root) its answer is sent
    bool release = false;     // Unlock heard (root: its transaction over); ends once idle
    int tries = 0;
    uint64_t timer = 0;
  };
  enum class Purpose { kRetry, kContact, kUnlink, kBackoff, kLockRetry, kUnlockRetry };
  struct TimerInfo {
    Purpose purpose;
    int slot;
  };

  uint64_t SetTimer(Purpose p, int slot, double delay, Effects& out);
  double RetryInterval(int tries) const;  // after `tries` sends
  void Send(int slot, const Message& m, Effects& out) { out.sends.push_back({slot, m}); }
  void Start(TxnKind kind, int slot, Effects& out);
  void TryStartWork(Effects& out);
  void Finish(Effects& out);  // unlocks and starts what waits
  void ApplyHalf(bool coordinator, Effects& out);
  void QueueUpdates(int except_slot);
  void StartUnlinkClock(int slot, Effects& out);
  void Release(int slot, Effects& out);
  synth::RuleKind RuleKindOf(TxnKind k) const;
  // The locked protocol.
  // Nothing to do or to pass on: no transaction, no update due, no Unlock
  // that its child has not acknowledged (that child is still locked).
  bool Idle() const { return !txn_ && work_.empty() && backoff_.empty() && unlocking_.empty(); }
  void BeginLock(int link_slot, int unlink_slot, Effects& out);
  void OnLockMessage(int slot, const Message& m, Effects& out);
  void LockAnswered(Effects& out);  // every child answered
  void LockAcquired(Effects& out);  // root: go ahead with its transaction
  void TryEndLock(Effects& out);
  void SendUnlocks(Effects& out);
  void SetLockTimer(Purpose p, int tries, Effects& out);
  bool AdmitLockedOffer(int slot, const Message& m, Effects& out);
  void OnLockRetryTimer(uint64_t id, Effects& out);
  void OnUnlockRetryTimer(uint64_t id, Effects& out);
  void OnRetryTimer(uint64_t id, Effects& out);
  bool AdmitLockedAccept(int slot, const Message& m, Effects& out);
  // A message of the locked protocol: its type and the lock's id.
  static Message LockMessage(MsgType type, uint64_t lock);
  // The plain protocol's messages (`mine`: about our transaction on `slot`).
  void OnOffer(int slot, const Message& m, bool mine, Effects& out);
  void OnAccept(int slot, const Message& m, bool mine, Effects& out);
  void OnReject(int slot, const Message& m, bool mine, Effects& out);
  void OnCommit(int slot, const Message& m, bool mine, Effects& out);
  void Reject(int slot, const Message& m, RejectReason why, Effects& out);

  const uint32_t id_;
  const synth::Ruleset& rules_;
  const ControllerOptions o_;
  const int n_;
  Rng rng_;
  synth::Label label_;
  std::vector<Port> ports_;  // by slot, 1..N
  std::optional<Txn> txn_;
  struct Work {
    TxnKind kind;
    int slot;
  };
  std::deque<Work> work_;
  std::set<int> update_pending_;
  std::set<int> backoff_;  // bonds whose update is retried after a backoff
  std::optional<Lock> lock_;
  std::optional<Message> held_offer_;            // participant: the link offer our lock is taken for
  std::optional<Message> held_accept_;           // coordinator: the Accept our lock is taken for
  std::unordered_map<int, uint64_t> unlocking_;  // child slot -> lock whose Unlock it has not acknowledged
  uint64_t unlock_timer_ = 0;
  int unlock_tries_ = 0;
  std::deque<uint64_t> ended_locks_;    // recent, so that a late Lock is not taken again
  std::deque<uint64_t> refused_locks_;  // recent, answered LockFailed (again, if asked again)
  uint64_t next_lock_ = 1;
  std::unordered_map<uint64_t, TimerInfo> timers_;
  uint64_t next_timer_ = 1;
  uint64_t next_txn_ = 1;
  ControllerCounters counters_;
};

}  // namespace flotilla::agent
