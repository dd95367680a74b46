// A robot process's host (robot_host.h) as the state its parts share: one
// class, its methods in a file a concern, as Cyclone's own core splits a
// participant's life: robot_host_core.cc (set-up, the main loop, the end,
// RobotHost::Create), robot_world.cc (the world's clock, roster and latch
// states; the world lost and back), robot_links.cc (link messages: taken,
// held for their time, delivered, the writers to peers), robot_effects.cc
// (a controller's effects out, the robots' status), robot_rounds.cc
// (virtual time). Private to agent/.
#pragma once

#include <spdlog/spdlog.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>
#include <queue>
#include <set>
#include <unordered_map>
#include "agent/sample_checks.h"
#include "agent/sample_limits.h"
#include "agent/sim_clock.h"
#include "idl/bus.h"
#include "idl/host_clock.h"
#include "idl/rejections.h"
#include "idl/sender.h"
#include "agent/robot_host.h"

namespace flotilla::agent::host {

inline int64_t WallNs() { return bus::MonotonicNs(); }
inline int64_t ToNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }
inline double ToS(int64_t ns) { return static_cast<double>(ns) * 1e-9; }

// The longest wait between looks at the bus, once the robots are announced:
// the bus, the next delivery or timer and the listener wake this thread
// sooner, so an idle robot process wakes 4 times a second, not 50 (250
// idle processes kept a core busy). Before that, the matching of the
// writers is polled (no condition tells it), and so are a round's writers.
constexpr int64_t kIdleWaitNs = 250'000'000;
constexpr int64_t kPollNs = 20'000'000;
// Every robot's status is written again this often (wall), changed or not:
// a robot given up for dead (a stopped or starved process) is seen alive
// again by a fresh sample once its lease holds again.
constexpr int64_t kStatusRefreshNs = 1'000'000'000;
// The world's clock not alive (its writer's liveliness lease, or its
// participant unmatched) this long (wall) is gone; less is this process
// having been stopped or starved, or cut from the world, past the lease
// (rediscovered within the discovery interval, 1 s in deploy/cyclonedds.xml).
// A world killed is seen within its lease and this grace; the launcher,
// which sees its world end, stops the agents at once.
constexpr int64_t kWorldGraceNs = 5'000'000'000;
constexpr size_t kLinkWriterCache = 32;      // writers to peer hosts kept open
constexpr uint8_t kProbe = 255;            // a LinkMessage type: a new writer's hello, not for a controller
constexpr size_t kMaxSamples = 4096;  // latency samples kept (a reservoir)
// What the hosted connectors may have waiting, each on average (held for
// their time, or ahead of their contact's notice): more is a flood.
constexpr size_t kMaxWaitingPerConnector = 256;
constexpr double kMaxAheadS = 1e4;  // a delivery time further ahead (simulated) is no link's
// Virtual time: a round whose inputs are not all in after this long (wall)
// has lost them (the world or a peer is gone).
constexpr int64_t kRoundWaitNs = 60'000'000'000;

class Host final : public RobotHost {
 public:
  Host(const HostConfig& c, bus::Participant pp)
      : c_(c), pp_(std::move(pp)), limits_(*c.rules, c.modules),
        rejected_("agent process " + std::to_string(c.host)) {
    hosts_ = (c.modules + c.robots_per_host - 1) / c.robots_per_host;
    links_to_.assign(static_cast<size_t>(hosts_), 0);
    first_ = c.host * c.robots_per_host;
    count_ = std::min(c.robots_per_host, c.modules - first_);
    here_ = HostedRobots{first_, count_, c.host, c.robots_per_host};
    link_schedule_ = LinkSchedule(c.link, c.interventions);
    if (!c.restarted) kill_ns_ = KillNs(-1);
    robots_.reserve(count_);
    for (int i = 0; i < count_; ++i) {
      const uint32_t id = static_cast<uint32_t>(first_ + i);
      robots_.push_back(Robot{Controller(id, *c.rules, c.controller, c.seed), {}, Rng(c.seed ^ kLinkSeed, id)});
      robots_.back().ports.assign(c.rules->connectors() + 1, Port{});
    }
  }

  Status Init();

  HostEnd Run(const std::atomic<bool>& stop) override;

  static void OnBusData(dds_entity_t, void* arg);

  // Holds the lock and marks this thread as its holder.
  class HostLock {
   public:
    explicit HostLock(Host& h) : h_(h), lock_(h.mu_) { h_.owner_.store(std::this_thread::get_id()); }
    HostLock(Host& h, std::unique_lock<std::mutex> held) : h_(h), lock_(std::move(held)) {
      h_.owner_.store(std::this_thread::get_id());
    }
    ~HostLock() { h_.owner_.store(std::thread::id()); }
    HostLock(const HostLock&) = delete;
    HostLock& operator=(const HostLock&) = delete;

   private:
    Host& h_;
    std::unique_lock<std::mutex> lock_;
  };

  // Takes link messages and delivers what is due, until no message is left
  // (deliveries can write to robots of this process).
  void Pump();

  // The world came back after this process lost it (stopped, or starved,
  // past the world's lease): the world gave its robots up for dead then and
  // released their latches, so they let go of theirs too (a bond lost
  // without a rule: the robot starts again, as PROTOCOL.md says).
  void WorldBack();

  // The world's word on which participant hosts each process.
  void TakeRoster();

  void TakeLatchStates();

  // When the next delivery or timer is due (simulated), INT64_MAX if none.
  int64_t NextDue() const;

  int TakeLinks();

  // The world is the first participant heard from that names itself this
  // run's world (its clock, or a latch state that outran the clock on the
  // other thread); any other is refused.
  bool FromWorld(const bus::Sender* from);

  bool ClockHolds(const flotilla_dds_Clock& s, const dds_sample_info_t& info);

  bool LatchHolds(const flotilla_dds_LatchState& s, const dds_sample_info_t& info);

  // A robot of another process that shares this one's partition (hub
  // discovery, bus::MailboxGroup): what is addressed to it is not for here,
  // and nothing is wrong with it.
  bool ForNeighbour(uint32_t robot) const {
    const int host = static_cast<int>(robot / static_cast<uint32_t>(c_.robots_per_host));
    return host != c_.host && limits_.Robot(robot) && host / c_.mailbox_group == c_.host / c_.mailbox_group;
  }

  // A link message from the bus: from the world's relay or from the
  // process that hosts its sender (the first participant to claim that
  // process), between robots and connectors of the swarm, with what the
  // ruleset can say, in time, new (sequence numbers), and not a flood.
  bool LinkHolds(const flotilla_dds_LinkMessage& s, const dds_sample_info_t& info);

  // Virtual time (PROTOCOL.md): each grant from this run's world is a
  // round, taken in order; false when a round cannot be completed.
  bool TakeGrants();

  // One round: wait until everything sent to this process before it is in
  // (the grant's counts), then the world's latch states in the order
  // written, the link messages of earlier rounds, and everything due up to
  // the round's time; then the report.
  bool RunRound(uint64_t round, int64_t time_ns, uint64_t want_links, uint64_t want_latches);

  // What a round receives, counted as its senders counted it: latch states
  // from the world, link messages from this run's processes and the relay.
  void TakeRoundInputs();

  const HostStats& stats() const override { return stats_; }
  int first_robot() const override { return first_; }
  int robot_count() const override { return count_; }

 private:
  static constexpr uint64_t kLinkSeed = 0x11A4'5EED'0000'0003ull;
  struct Port {
    uint64_t contact = 0;  // the current latch here, 0 for none
    uint32_t peer = 0;
    int peer_slot = 0;
    LinkDirection dir;
    uint64_t seen = 0;     // the newest contact id this port has heard of
  };
  struct Robot {
    Controller c;
    std::vector<Port> ports;
    Rng rng;
    uint64_t status_seq = 0;
    bool dirty = true;
    // Link messages delivered to it (their latency measured) and, of them,
    // those later than c_.late_hop_s beyond their delay.
    uint64_t hops = 0, late_hops = 0;
  };
  struct Delivery {
    int64_t at;
    uint64_t seq;
    int robot, slot;
    uint64_t contact;
    Message msg;
    int64_t sent_wall, delay_ns;
    int64_t arrived_wall;  // when the bus handed it to this host
    uint64_t segment;      // the clock's segment then
    // Messages due at one time go in the order of their senders' numbering,
    // not of their arrival, so that virtual time's rounds are repeatable.
    uint32_t src_host;
    uint64_t src_seq;
    bool operator>(const Delivery& o) const {
      if (at != o.at) return at > o.at;
      if (src_host != o.src_host) return src_host > o.src_host;
      if (src_seq != o.src_seq) return src_seq > o.src_seq;
      return seq > o.seq;
    }
  };
  struct TimerEv {
    int64_t at;
    uint64_t seq;
    int robot;
    uint64_t id;
    bool operator>(const TimerEv& o) const { return at != o.at ? at > o.at : seq > o.seq; }
  };

  int64_t Now() { return c_.virtual_time ? vt_now_ : clock_.Now(WallNs()); }
  // The schedule's kill of this process: the earliest kill of one of its
  // robots after `after_s` (simulated), INT64_MAX for none.
  int64_t KillNs(double after_s) const;
  // Killed by the schedule at simulated time `now`: this process dies at
  // once, as a fault (SIGKILL: no goodbye on the bus).
  [[noreturn]] void Die(int64_t now);
  // Live interventions from the world (after the plan's schedule): a link
  // change from its time on; a kill of this process at once (virtual time:
  // at the grant of its time).
  void TakeInterventions();
  // Virtual time: until `want` live interventions are in (a round needs
  // every one the world wrote before its grant).
  bool WaitForInterventions(uint32_t want, int64_t deadline);

  void OnLatchState(const flotilla_dds_LatchState& s);

  void OnLink(const flotilla_dds_LinkMessage& s);

  void ProcessDue();

  // The writer for a message to `host`: a direct one (robot to robot) once
  // that process's reader is known to have matched it; until then it would
  // hold the message for the whole discovery of a new endpoint (tens of
  // milliseconds, i.e. simulated seconds), so it goes through the world's
  // relay, whose endpoints were matched before the clock started.
  dds_entity_t LinkWriter(int host);
  // Drops the least recently used writer that no current contact needs.
  void Evict();
  bool InUse(int host) const;

  // An event for robot r's controller (`f` calls one of its On... methods),
  // and what came of it written out.
  template <typename F>
  void Handle(int r, F&& f) {
    Effects out;
    f(robots_[r].c, out);
    ApplyEffects(r, out);
  }
  void ApplyEffects(int r, Effects& out);
  void WriteRuleEvents(Robot& robot, const Effects& out, int64_t now);
  void SendOverTheLink(Robot& robot, const Effects::Send& s, int64_t now);
  void WriteLatchRequests(const Robot& robot, const Effects& out, int64_t now);

  // The world's readers of what this process writes, and the recording
  // monitors' reader of rule events, matched on this side: a reliable
  // writer sends nothing to a reader it has not matched yet, even one that
  // has matched it (discovery is not symmetric), so a first rule event
  // written before would be missing from the recording.
  bool WritersMatched() const {
    return bus::MatchedReaders(request_w_.get()) > 0 && bus::MatchedReaders(event_w_.get()) >= 1 + c_.observers;
  }

  // Whether the robots may announce themselves: their writers matched, or
  // the wait for the monitors over (one that died does not hold the run).
  bool MayAnnounce(int64_t start);

  void PublishStatus(int r);

  // Rule events are durable (idl/README.md): one written while the world's
  // reader is not matched (a process stopped past the world's lease) reaches
  // it when it is matched again.
  void WriteEvent(const flotilla_dds_RuleEvent& e) {
    if (Write(event_w_.get(), &e, e.kind == bus::kResetEvent ? "label reset" : "rule event")) ++events_out_;
  }

  bool Write(dds_entity_t w, const void* sample, const char* what);

  void Finish();
  // Run's steps.
  void Prepare();
  void Wait();
  bool TakeClock();
  bool WorldGone();
  void WriteWhatChanged();

  const HostConfig c_;
  bus::Participant pp_;
  int hosts_ = 0, first_ = 0, count_ = 0;
  std::vector<Robot> robots_;
  bus::Entity clock_r_, latch_r_, link_r_, status_w_, request_w_, event_w_, relay_w_, ws_, wake_, intervention_r_;
  // The main thread and the link listener share this host's state under mu_.
  std::mutex mu_;
  std::atomic<std::thread::id> owner_{};
  std::atomic<uint64_t> handoffs_{0};  // link data the listener left to the main thread
  std::thread::id main_thread_ = std::this_thread::get_id();  // the one that may create entities
  std::vector<int> wanted_writers_;                            // hosts whose writer the listener asked for
  struct CachedWriter {
    bus::Entity w;
    uint64_t last_use = 0;
    bool matched = false;
  };
  std::unordered_map<int, CachedWriter> link_w_;
  uint64_t use_ = 0;
  SimClock clock_;
  uint32_t last_bus_hop_us_ = 0;  // the newest message's bus hop from another process
  const std::pair<uint64_t, uint64_t> boot_ = bus::BootId();
  bool running_ = false;
  std::priority_queue<Delivery, std::vector<Delivery>, std::greater<Delivery>> deliveries_;
  std::vector<Delivery> early_;
  std::priority_queue<TimerEv, std::vector<TimerEv>, std::greater<TimerEv>> timers_;
  uint64_t seq_ = 0, event_seq_ = 0;
  int64_t last_refresh_ = 0;  // wall: every status written again
  int64_t start_ns_ = 0;       // wall: when Run began
  bool world_seen_ = false;    // the world's clock writer seen alive once
  int64_t world_lost_at_ = 0; // wall: the world's clock unmatched since (0: matched)
  std::unordered_map<int, uint64_t> send_seq_;  // link messages to each process, numbered from 1
  // Who may say what (under the lock): the swarm's limits, the world's
  // participant (the first to write this run's clock as its world), each
  // process's (the world's roster), the newest link sequence numbers from
  // each process, each reader's senders.
  const SampleLimits limits_;
  HostedRobots here_;
  bus::Rejections rejected_;
  std::optional<dds_guid_t> world_pp_;
  std::unordered_map<int, dds_guid_t> roster_;
  std::unordered_map<int, SeqWindow> seq_in_;
  bus::Entity roster_r_;
  bus::Senders clock_s_, latch_s_, link_s_, roster_s_, intervention_s_;
  HostStats stats_;
  Rng sample_rng_{0x5A3B1E5, 0};
  // Virtual time: the round granted last and its time; what this process
  // sent in all (link messages by process, latch requests, rule events) and
  // the earliest delivery it sent in this round; what it received in all;
  // what arrived for the next round.
  bus::Entity grant_r_, report_w_, round_ws_;
  bus::Senders grant_s_;
  uint64_t vt_round_ = 0;
  int64_t vt_now_ = 0;
  LinkSchedule link_schedule_;
  int64_t kill_ns_ = INT64_MAX;  // the schedule kills this process then (simulated)
  int64_t started_ns_ = 0;       // started again: when its clock first ran (simulated)
  std::set<uint32_t> live_seen_;  // live interventions taken (by index)
  uint32_t live_in_ = 0;
  std::vector<uint64_t> links_to_;
  uint64_t requests_out_ = 0, events_out_ = 0;
  int64_t round_sent_ns_ = INT64_MAX;
  uint64_t links_in_ = 0, latches_in_ = 0;
  uint64_t granted_links_ = UINT64_MAX, granted_latches_ = UINT64_MAX;  // the last grant taken part in
  bool writers_matched_ = false;
  bool announced_ = false;  // the robots' first status written (MayAnnounce)
  std::vector<flotilla_dds_LatchState> pending_latches_;
  std::vector<flotilla_dds_LinkMessage> arrived_;
};

}  // namespace flotilla::agent::host
