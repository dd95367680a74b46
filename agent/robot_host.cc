#include "agent/robot_host.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>
#include <queue>
#include <unordered_map>

#include "agent/sample_checks.h"
#include "agent/sample_limits.h"
#include "agent/sim_clock.h"
#include "idl/bus.h"
#include "idl/host_clock.h"
#include "idl/rejections.h"
#include "idl/sender.h"

namespace flotilla::agent {

namespace {

int64_t WallNs() { return bus::MonotonicNs(); }
int64_t ToNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }
double ToS(int64_t ns) { return static_cast<double>(ns) * 1e-9; }

constexpr int64_t kIdleWaitNs = 20'000'000;  // the longest wait between looks at the bus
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
    robots_.reserve(count_);
    for (int i = 0; i < count_; ++i) {
      const uint32_t id = static_cast<uint32_t>(first_ + i);
      robots_.push_back(Robot{Controller(id, *c.rules, c.controller, c.seed), {}, Rng(c.seed ^ kLinkSeed, id)});
      robots_.back().ports.assign(c.rules->connectors() + 1, Port{});
    }
  }

  Status Init() {
    const std::vector<std::string> mine = {bus::HostPartition(c_.host)};
    const std::vector<std::string> world = {bus::kWorldPartition};
    struct Want {
      bus::Entity* e;
      bus::Topic t;
      bool writer;
      const std::vector<std::string>* parts;
    };
    const std::vector<std::string> none;
    for (const Want& w : {Want{&clock_r_, bus::Topic::kClock, false, &none},
                          Want{&latch_r_, bus::Topic::kLatchState, false, &mine},
                          Want{&roster_r_, bus::Topic::kRoster, false, &none},
                          Want{&link_r_, bus::Topic::kLink, false, &mine},
                          Want{&status_w_, bus::Topic::kRobotStatus, true, &none},
                          Want{&request_w_, bus::Topic::kLatchRequest, true, &world},
                          Want{&event_w_, bus::Topic::kRuleEvent, true, &world},
                          Want{&relay_w_, bus::Topic::kLink, true, &world}}) {
      auto e = w.writer ? pp_.Writer(w.t, *w.parts) : pp_.Reader(w.t, *w.parts);
      if (!e.ok()) return e.status();
      *w.e = std::move(e).value();
    }
    clock_s_ = bus::Senders(clock_r_.get());
    latch_s_ = bus::Senders(latch_r_.get());
    link_s_ = bus::Senders(link_r_.get());
    roster_s_ = bus::Senders(roster_r_.get());
    ws_ = bus::Entity(dds_create_waitset(pp_.get()));
    const dds_entity_t rc = dds_create_readcondition(clock_r_.get(), DDS_ANY_STATE);
    if (rc < 0 || dds_waitset_attach(ws_.get(), rc, 0) != DDS_RETCODE_OK) {
      return Status::Unavailable("cannot wait on the bus");
    }
    wake_ = bus::Entity(dds_create_guardcondition(pp_.get()));
    if (!wake_ || dds_waitset_attach(ws_.get(), wake_.get(), 0) != DDS_RETCODE_OK) {
      return Status::Unavailable("cannot wait on the bus");
    }
    if (c_.virtual_time) {
      auto g = pp_.Reader(bus::Topic::kTimeGrant, none);
      if (!g.ok()) return g.status();
      grant_r_ = std::move(g).value();
      auto w = pp_.Writer(bus::Topic::kTimeReport, world);
      if (!w.ok()) return w.status();
      report_w_ = std::move(w).value();
      grant_s_ = bus::Senders(grant_r_.get());
      // In virtual time this thread takes everything itself: it waits on
      // the grants and, within a round, on what the round must receive (on
      // a waitset of its own: between rounds link messages and latch states
      // wait untaken, and would keep the main one awake).
      round_ws_ = bus::Entity(dds_create_waitset(pp_.get()));
      struct Wait {
        const bus::Entity* reader;
        const bus::Entity* waitset;
      };
      for (const Wait& on : {Wait{&grant_r_, &ws_}, Wait{&link_r_, &round_ws_}, Wait{&latch_r_, &round_ws_}}) {
        const dds_entity_t cond = dds_create_readcondition(on.reader->get(), DDS_ANY_STATE);
        if (cond < 0 || dds_waitset_attach(on.waitset->get(), cond, 0) != DDS_RETCODE_OK) {
          return Status::Unavailable("cannot wait on the bus");
        }
      }
    }
    return Status::Ok();
  }

  HostEnd Run(const std::atomic<bool>& stop) override {
    main_thread_ = std::this_thread::get_id();
    const int64_t start = WallNs();
    {
      HostLock lock(*this);
      // A small swarm opens its writers to every process now, while the world
      // waits for discovery, so that no endpoint is discovered mid-run.
      const int hosts = (c_.modules + c_.robots_per_host - 1) / c_.robots_per_host;
      if (c_.direct_links && static_cast<size_t>(hosts) <= kLinkWriterCache) {
        for (int h = 0; h < hosts; ++h) {
          if (h != c_.host) LinkWriter(h);
        }
      }
      // Written once the writers are matched (MayAnnounce).
      for (Robot& r : robots_) r.dirty = true;
    }
    // Link messages and latch states are handled where they arrive, on
    // Cyclone's receive thread (no hand-off to this one: the hop latency the
    // benchmark measures, and a latch state is then seen before the peer's
    // first message over it); this thread keeps the clock and timers, and
    // takes what the listener could not. In virtual time this thread takes
    // everything, round by round.
    if (!c_.virtual_time) {
      dds_listener_t* listener = dds_create_listener(this);
      dds_lset_data_available(listener, &Host::OnBusData);
      dds_set_listener(link_r_.get(), listener);
      dds_set_listener(latch_r_.get(), listener);
      dds_delete_listener(listener);
    }
    HostEnd end = HostEnd::kInterrupted;
    bool world_seen = false;
    while (!stop.load(std::memory_order_relaxed)) {
      int64_t timeout = kIdleWaitNs;
      {
        HostLock lock(*this);
        if (running_ && !c_.virtual_time && NextDue() != INT64_MAX) {
          timeout = std::min(timeout, clock_.WallUntil(NextDue(), WallNs()));
        }
      }
      if (timeout > 0) dds_waitset_wait(ws_.get(), nullptr, 0, timeout);
      dds_set_guardcondition(wake_.get(), false);
      HostLock lock(*this);
      bool stopped = false;
      bus::TakeAll<flotilla_dds_Clock>(clock_r_.get(), [&](const flotilla_dds_Clock& s, const dds_sample_info_t& info) {
        if (!info.valid_data || !ClockHolds(s, info)) return;
        // Running (1) or paused (3): the clock runs at the factor, or stands.
        const bool on = s.state == 1 || s.state == 3;
        const double rate = s.state == 1 ? s.real_time_factor : 0;
        if (on && s.boot_id_hi == boot_.first && s.boot_id_lo == boot_.second && boot_.first != 0) {
          clock_.SetExact({s.anchor_wall_ns, s.anchor_sim_ns, rate});
        } else {
          clock_.Update(s.sim_time_ns, on ? rate : s.real_time_factor, WallNs());
        }
        if (on && !running_) {
          running_ = true;
          stats_.discovered_after_s = ToS(WallNs() - start);
          spdlog::info("clock running after {:.2f} s", stats_.discovered_after_s);
        }
        if (s.state == 2) stopped = true;
      });
      if (stopped) {
        end = HostEnd::kStopped;
        break;
      }
      dds_subscription_matched_status_t ms{};
      dds_get_subscription_matched_status(clock_r_.get(), &ms);
      dds_liveliness_changed_status_t live{};
      dds_get_liveliness_changed_status(clock_r_.get(), &live);
      if (ms.current_count > 0 && live.alive_count > 0) {
        world_seen = true;
        // Back once the world takes what this process writes again (a
        // reliable writer keeps it until the world's reader acknowledges).
        if (world_lost_at_ != 0 && bus::MatchedReaders(event_w_.get()) > 0 &&
            bus::MatchedReaders(request_w_.get()) > 0) {
          WorldBack();
        }
      } else if (world_seen) {
        // Lost for a moment (this process was stopped or starved past the
        // world's lease) or for good: a grace period tells them apart.
        const int64_t wall = WallNs();
        if (world_lost_at_ == 0) world_lost_at_ = wall;
        if (wall - world_lost_at_ > kWorldGraceNs) {
          spdlog::warn("the world's clock is gone");
          end = HostEnd::kWorldGone;
          break;
        }
      }
      TakeRoster();
      if (c_.virtual_time) {
        if (!TakeGrants()) {
          end = HostEnd::kWorldGone;
          break;
        }
      } else {
        TakeLatchStates();
        Pump();
      }
      // Writers the listener wanted, opened here (with their probe).
      for (int host : wanted_writers_) LinkWriter(host);
      wanted_writers_.clear();
      if (const int64_t wall = WallNs(); wall - last_refresh_ >= kStatusRefreshNs) {
        for (Robot& r : robots_) r.dirty = true;
        last_refresh_ = wall;
      }
      if (!announced_) announced_ = MayAnnounce(start);
      for (int i = 0; i < count_ && announced_; ++i) {
        if (robots_[i].dirty) PublishStatus(i);
      }
    }
    // No callback may run past here (it would outlive this host's state);
    // Cyclone waits for one in progress. Not under the lock it takes.
    dds_set_listener(link_r_.get(), nullptr);
    dds_set_listener(latch_r_.get(), nullptr);
    HostLock lock(*this);
    Finish();
    return end;
  }

  static void OnBusData(dds_entity_t, void* arg) {
    Host* h = static_cast<Host*>(arg);
    // A write to a robot of this same process is delivered in the writing
    // thread, which holds the lock: it pumps the reader itself when done.
    if (h->owner_.load() == std::this_thread::get_id()) return;
    // Never wait here: Cyclone serializes this callback with local
    // deliveries, which the main thread makes while it holds the lock. If
    // the main thread is busy, it is woken to take the data itself.
    std::unique_lock<std::mutex> held(h->mu_, std::try_to_lock);
    if (!held.owns_lock()) {
      ++h->handoffs_;
      dds_set_guardcondition(h->wake_.get(), true);
      return;
    }
    HostLock lock(*h, std::move(held));
    const int64_t due = h->NextDue();
    h->TakeLatchStates();
    h->Pump();
    for (int i = 0; i < h->count_; ++i) {
      if (h->robots_[i].dirty) h->PublishStatus(i);
    }
    // A message or a timer due sooner than the main thread's wait.
    if (h->NextDue() < due) dds_set_guardcondition(h->wake_.get(), true);
  }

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
  void Pump() {
    for (;;) {
      const int n = TakeLinks();
      if (running_) ProcessDue();
      if (n == 0) return;
    }
  }

  // The world came back after this process lost it (stopped, or starved,
  // past the world's lease): the world gave its robots up for dead then and
  // released their latches, so they let go of theirs too (a bond lost
  // without a rule: the robot starts again, as PROTOCOL.md says).
  void WorldBack() {
    spdlog::warn("the world is back after {:.1f} s: the latches it released are let go", ToS(WallNs() - world_lost_at_));
    world_lost_at_ = 0;
    for (int r = 0; r < count_; ++r) {
      for (size_t slot = 1; slot < robots_[r].ports.size(); ++slot) {
        Port& p = robots_[r].ports[slot];
        if (p.contact == 0) continue;
        p.contact = 0;
        ++stats_.releases;
        Handle(r, [&](Controller& c, Effects& out) { c.OnReleased(static_cast<int>(slot), out); });
      }
    }
  }

  // The world's word on which participant hosts each process.
  void TakeRoster() {
    bus::TakeAll<flotilla_dds_Roster>(roster_r_.get(), [&](const flotilla_dds_Roster& s, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (s.run_id != c_.run_id || !FromWorld(roster_s_.Of(info.publication_handle))) {
        rejected_.Count("roster", "not from this run's world");
        return;
      }
      dds_guid_t g{};
      std::memcpy(g.v, s.participant, sizeof g.v);
      const int host = static_cast<int>(s.host);
      // A process started again (swarm.restart "fresh") numbers its link
      // messages from 1 again.
      if (auto it = roster_.find(host); it != roster_.end() && !bus::SameParticipant(it->second, g)) seq_in_.erase(host);
      roster_[host] = g;
    });
  }

  void TakeLatchStates() {
    bus::TakeAll<flotilla_dds_LatchState>(latch_r_.get(),
                                          [&](const flotilla_dds_LatchState& s, const dds_sample_info_t& info) {
                                            if (info.valid_data && LatchHolds(s, info)) OnLatchState(s);
                                          });
  }

  // When the next delivery or timer is due (simulated), INT64_MAX if none.
  int64_t NextDue() const {
    int64_t t = INT64_MAX;
    if (!deliveries_.empty()) t = deliveries_.top().at;
    if (!timers_.empty()) t = std::min(t, timers_.top().at);
    return t;
  }

  int TakeLinks() {
    return bus::TakeAll<flotilla_dds_LinkMessage>(link_r_.get(),
                                           [&](const flotilla_dds_LinkMessage& s, const dds_sample_info_t& info) {
                                             if (info.valid_data && LinkHolds(s, info)) OnLink(s);
                                           });
  }

  // The world is the first participant heard from that names itself this
  // run's world (its clock, or a latch state that outran the clock on the
  // other thread); any other is refused.
  bool FromWorld(const bus::Sender* from) {
    if (!from || from->id.role != bus::Role::kWorld || from->id.run_id != c_.run_id) return false;
    if (!world_pp_) world_pp_ = from->participant;
    return bus::SameParticipant(*world_pp_, from->participant);
  }

  bool ClockHolds(const flotilla_dds_Clock& s, const dds_sample_info_t& info) {
    if (s.run_id != c_.run_id || !FromWorld(clock_s_.Of(info.publication_handle))) {
      rejected_.Count("clock", "not from this run's world");
      return false;
    }
    if (const char* why = ClockProblem(s)) {
      rejected_.Count("clock", why);
      return false;
    }
    return true;
  }

  bool LatchHolds(const flotilla_dds_LatchState& s, const dds_sample_info_t& info) {
    if (!FromWorld(latch_s_.Of(info.publication_handle))) {
      rejected_.Count("latch state", "not from the world");
      return false;
    }
    if (const char* why = LatchStateProblem(limits_, here_, s)) {
      rejected_.Count("latch state", why);
      return false;
    }
    return true;
  }

  // A link message from the bus: from the world's relay or from the
  // process that hosts its sender (the first participant to claim that
  // process), between robots and connectors of the swarm, with what the
  // ruleset can say, in time, new (sequence numbers), and not a flood.
  bool LinkHolds(const flotilla_dds_LinkMessage& s, const dds_sample_info_t& info) {
    if (s.type == kProbe) return true;  // ignored by OnLink
    const bus::Sender* from = link_s_.Of(info.publication_handle);
    if (!from) {
      rejected_.Count("link", "unknown writer");
      return false;
    }
    const bool relayed = FromWorld(from);
    const int src_host = static_cast<int>(s.src / static_cast<uint32_t>(c_.robots_per_host));
    if (!relayed) {
      if (from->id.role != bus::Role::kAgent || from->id.run_id != c_.run_id || from->id.host != src_host ||
          !limits_.Robot(s.src)) {
        rejected_.Count("link", "not from the process that hosts the sender");
        return false;
      }
      // The roster is the world's word; until it is here, the claim.
      if (auto it = roster_.find(src_host); it != roster_.end() && !bus::SameParticipant(it->second, from->participant)) {
        rejected_.Count("link", "not from the participant the world bound to the sender's process");
        return false;
      }
    }
    if (const char* why = LinkMessageProblem(limits_, here_, s)) {
      rejected_.Count("link", why);
      return false;
    }
    const int r = static_cast<int>(s.dst) - first_;
    if (running_) {
      const int64_t now = Now();
      const int64_t behind = ToNs(std::max(60.0, 30 * clock_.rate()));
      if (s.deliver_ns > now + ToNs(kMaxAheadS) || s.deliver_ns < now - behind) {
        rejected_.Count("link", "delivery time out of the run");
        return false;
      }
    }
    const Port& p = robots_[r].ports[s.dst_slot];
    if (s.contact == p.contact && (s.src != p.peer || s.src_slot != p.peer_slot)) {
      rejected_.Count("link", "not from the robot across the contact");
      return false;
    }
    if (deliveries_.size() + early_.size() >= kMaxWaitingPerConnector * robots_.size() * limits_.connectors()) {
      rejected_.Count("link", "flood (too many waiting on one connector)");
      return false;
    }
    if (!seq_in_[src_host].Accept(s.seq)) {
      rejected_.Count("link", "repeated or too old (sequence number)");
      return false;
    }
    return true;
  }

  // Virtual time (PROTOCOL.md): each grant from this run's world is a
  // round, taken in order; false when a round cannot be completed.
  bool TakeGrants() {
    struct Grant {
      uint64_t round;
      int64_t time_ns;
      uint64_t links, latches;
    };
    std::vector<Grant> got;
    bus::TakeLoaned<flotilla_dds_TimeGrant>(grant_r_.get(), [&](const flotilla_dds_TimeGrant& g,
                                                            const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (g.run_id != c_.run_id || !FromWorld(grant_s_.Of(info.publication_handle))) {
        rejected_.Count("time grant", "not from this run's world");
        return;
      }
      if (const char* why = TimeGrantProblem(hosts_, g)) {
        rejected_.Count("time grant", why);
        return;
      }
      const uint64_t last = got.empty() ? vt_round_ : got.back().round;
      if (g.round <= last) {
        rejected_.Count("time grant", "an old round");
        return;
      }
      got.push_back({g.round, g.time_ns, g.links_to._buffer[c_.host], g.latches_to._buffer[c_.host]});
    });
    for (const Grant& g : got) {
      running_ = true;
      // Nothing new to receive and nothing due by then: this process sits
      // the round out, as the world decides from the same grant.
      if (g.links == granted_links_ && g.latches == granted_latches_ && NextDue() > g.time_ns) continue;
      granted_links_ = g.links;
      granted_latches_ = g.latches;
      if (!RunRound(g.round, g.time_ns, g.links, g.latches)) return false;
    }
    return true;
  }

  // One round: wait until everything sent to this process before it is in
  // (the grant's counts), then the world's latch states in the order
  // written, the link messages of earlier rounds, and everything due up to
  // the round's time; then the report.
  bool RunRound(uint64_t round, int64_t time_ns, uint64_t want_links, uint64_t want_latches) {
    const int64_t deadline = WallNs() + kRoundWaitNs;
    for (;;) {
      TakeRoundInputs();
      // Before the first report, the world's readers of what this process
      // writes are matched on this side too: a reliable writer sends
      // nothing to a reader it has not matched yet, and a round would wait
      // for it for ever.
      if (!writers_matched_) writers_matched_ = WritersMatched() && bus::MatchedReaders(report_w_.get()) > 0;
      if (writers_matched_ && links_in_ >= want_links && latches_in_ >= want_latches) break;
      if (WallNs() > deadline) {
        spdlog::error("virtual time: round {} still waits for {} link messages and {} latch states after {:.0f} s",
                      round, want_links > links_in_ ? want_links - links_in_ : 0,
                      want_latches > latches_in_ ? want_latches - latches_in_ : 0, ToS(kRoundWaitNs));
        return false;
      }
      dds_waitset_wait(round_ws_.get(), nullptr, 0, kIdleWaitNs);
    }
    vt_round_ = round;
    vt_now_ = std::max(vt_now_, time_ns);
    for (const flotilla_dds_LatchState& s : pending_latches_) OnLatchState(s);
    pending_latches_.clear();
    size_t kept = 0;
    for (const flotilla_dds_LinkMessage& m : arrived_) {
      if (m.round < round) {
        OnLink(m);
      } else {
        arrived_[kept++] = m;  // sent in this round, as this process ran it: the next one's
      }
    }
    arrived_.resize(kept);
    round_sent_ns_ = INT64_MAX;
    ProcessDue();
    flotilla_dds_TimeReport r{};
    r.run_id = c_.run_id;
    r.host = static_cast<uint32_t>(c_.host);
    r.round = round;
    r.next_ns = NextDue() == INT64_MAX ? INT64_MAX : std::max(NextDue(), vt_now_);
    r.sent_ns = round_sent_ns_;
    r.requests = requests_out_;
    r.events = events_out_;
    r.links_to._buffer = links_to_.data();
    r.links_to._length = r.links_to._maximum = static_cast<uint32_t>(links_to_.size());
    r.links_to._release = false;
    return Write(report_w_.get(), &r, "time report");
  }

  // What a round receives, counted as its senders counted it: latch states
  // from the world, link messages from this run's processes and the relay.
  void TakeRoundInputs() {
    bus::TakeAll<flotilla_dds_LatchState>(latch_r_.get(), [&](const flotilla_dds_LatchState& s,
                                                             const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (FromWorld(latch_s_.Of(info.publication_handle))) ++latches_in_;
      if (LatchHolds(s, info)) pending_latches_.push_back(s);
    });
    bus::TakeAll<flotilla_dds_LinkMessage>(link_r_.get(), [&](const flotilla_dds_LinkMessage& s,
                                                             const dds_sample_info_t& info) {
      if (!info.valid_data || s.type == kProbe) return;
      const bus::Sender* from = link_s_.Of(info.publication_handle);
      if (from && (FromWorld(from) || (from->id.role == bus::Role::kAgent && from->id.run_id == c_.run_id))) {
        ++links_in_;
      }
      if (LinkHolds(s, info)) arrived_.push_back(s);
    });
  }

  const HostStats& stats() const override { return stats_; }
  int first_robot() const override { return first_; }
  int robot_count() const override { return count_; }

 private:
  static constexpr uint64_t kLinkSeed = 0x11A4'5EED'0000'0003ull;
  struct Port {
    uint64_t contact = 0;  // the current latch here, 0 for none
    uint32_t peer = 0;
    int peer_slot = 0;
    LinkDirection dir{nullptr};
    uint64_t seen = 0;     // the newest contact id this port has heard of
  };
  struct Robot {
    Controller c;
    std::vector<Port> ports;
    Rng rng;
    uint64_t status_seq = 0;
    bool dirty = true;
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

  void OnLatchState(const flotilla_dds_LatchState& s) {
    const int r = static_cast<int>(s.robot) - first_;
    if (r < 0 || r >= count_ || s.slot < 1 || s.slot >= robots_[r].ports.size()) return;
    Port& p = robots_[r].ports[s.slot];
    spdlog::trace("robot {}:{} latch state {} contact {} with {}:{} (port: contact {})", s.robot, s.slot, s.state,
                  s.contact, s.peer, s.peer_slot, p.contact);
    p.seen = std::max(p.seen, s.contact);
    if (s.state == 1) {
      if (p.contact != 0) Handle(r, [&](Controller& c, Effects& out) { c.OnReleased(s.slot, out); });
      p.contact = s.contact;
      p.peer = s.peer;
      p.peer_slot = s.peer_slot;
      p.dir = LinkDirection(&c_.link);
      ++stats_.contacts;
      Handle(r, [&](Controller& c, Effects& out) { c.OnContact(s.slot, s.peer, s.peer_slot, out); });
      // Messages that outran the world's notice of this contact.
      for (size_t i = 0; i < early_.size();) {
        Delivery& d = early_[i];
        if (d.robot == r && d.slot == s.slot && d.contact <= p.seen) {
          if (d.contact == p.contact) {
            deliveries_.push(d);
          } else {
            ++stats_.messages_dropped;
          }
          early_[i] = early_.back();
          early_.pop_back();
        } else {
          ++i;
        }
      }
    } else if (s.state == 3 && p.contact == s.contact) {
      p.contact = 0;
      ++stats_.releases;
      Handle(r, [&](Controller& c, Effects& out) { c.OnReleased(s.slot, out); });
    }
  }

  void OnLink(const flotilla_dds_LinkMessage& s) {
    if (s.type == kProbe) return;
    const int r = static_cast<int>(s.dst) - first_;
    if (r < 0 || r >= count_ || s.dst_slot < 1 || s.dst_slot >= robots_[r].ports.size()) return;
    const Message m = MessageOf(s);
    const int64_t arrived = WallNs();
    const uint32_t src_host = s.src / static_cast<uint32_t>(c_.robots_per_host);
    Delivery d{s.deliver_ns, seq_++, r,       s.dst_slot, s.contact,      m, s.sent_wall_ns,
               s.delay_ns,   arrived, clock_.segment(), src_host, s.seq};
    if (s.src / static_cast<uint32_t>(c_.robots_per_host) != static_cast<uint32_t>(c_.host)) {
      last_bus_hop_us_ = static_cast<uint32_t>(std::clamp<int64_t>((arrived - s.sent_wall_ns) / 1000, 1, UINT32_MAX));
    }
    const Port& p = robots_[r].ports[s.dst_slot];
    spdlog::trace("robot {}:{} hears type {} txn {:x} from {} over contact {} (port: contact {}, seen {})", s.dst,
                  s.dst_slot, s.type, s.txn, s.src, s.contact, p.contact, p.seen);
    if (s.contact > p.seen) {
      ++stats_.early;
      early_.push_back(d);
    } else if (s.contact == p.contact) {
      deliveries_.push(d);
    } else {
      ++stats_.messages_dropped;
    }
  }

  void ProcessDue() {
    for (;;) {
      const int64_t now = Now();
      const bool d = !deliveries_.empty() && deliveries_.top().at <= now;
      const bool t = !timers_.empty() && timers_.top().at <= now;
      if (!d && !t) return;
      if (d && (!t || deliveries_.top().at <= timers_.top().at)) {
        const Delivery x = deliveries_.top();
        deliveries_.pop();
        const Port& p = robots_[x.robot].ports[x.slot];
        if (p.contact != x.contact) {
          spdlog::trace("robot {}:{} drops txn {:x}: contact {} is gone", first_ + x.robot, x.slot, x.msg.txn,
                        x.contact);
          ++stats_.messages_dropped;
          continue;
        }
        ++stats_.messages_delivered;
        // A message whose way spanned a pause or a new factor has no one
        // wall-clock delay to compare with: its latency is not sampled.
        if (c_.virtual_time || x.segment != clock_.segment() || clock_.rate() <= 0) {
          Handle(x.robot, [&](Controller& c, Effects& out) { c.OnMessage(x.slot, x.msg, out); });
          continue;
        }
        // Reservoir of latency samples (a uniform subset of all deliveries).
        const double excess = ToS(WallNs() - x.sent_wall) - ToS(x.delay_ns) / clock_.rate();
        const double error = std::abs(ToS(now - x.at));
        const double bus = ToS(x.arrived_wall - x.sent_wall);
        const uint64_t k = stats_.hop_samples_seen++;
        if (stats_.hop_excess_s.size() < kMaxSamples) {
          stats_.hop_excess_s.push_back(excess);
          stats_.delay_error_s.push_back(error);
          stats_.bus_hop_s.push_back(bus);
        } else if (const uint64_t j = sample_rng_.Next() % (k + 1); j < kMaxSamples) {
          stats_.hop_excess_s[j] = excess;
          stats_.delay_error_s[j] = error;
          stats_.bus_hop_s[j] = bus;
        }
        Handle(x.robot, [&](Controller& c, Effects& out) { c.OnMessage(x.slot, x.msg, out); });
      } else {
        const TimerEv x = timers_.top();
        timers_.pop();
        Handle(x.robot, [&](Controller& c, Effects& out) { c.OnTimer(x.id, out); });
      }
    }
  }

  // The writer for a message to `host`: a direct one (robot to robot) once
  // that process's reader is known to have matched it; until then it would
  // hold the message for the whole discovery of a new endpoint (tens of
  // milliseconds, i.e. simulated seconds), so it goes through the world's
  // relay, whose endpoints were matched before the clock started.
  dds_entity_t LinkWriter(int host) {
    if (!c_.direct_links) return relay_w_.get();
    auto it = link_w_.find(host);
    if (it == link_w_.end() && std::this_thread::get_id() != main_thread_) {
      // Cyclone's receive thread (the link listener) must not create a
      // writer: that waits on the very thread it runs in, and the process
      // hangs. The main thread opens it; this message takes the relay.
      wanted_writers_.push_back(host);
      dds_set_guardcondition(wake_.get(), true);
      return relay_w_.get();
    }
    if (it == link_w_.end()) {
      if (link_w_.size() >= kLinkWriterCache) Evict();
      auto w = pp_.Writer(bus::Topic::kLink, {bus::HostPartition(host)});
      if (!w.ok()) {
        spdlog::error("{}", w.status().ToString());
        return relay_w_.get();
      }
      it = link_w_.emplace(host, CachedWriter{std::move(w).value(), 0, false}).first;
      // A writer matches the readers it knows at once, but a reader drops
      // data from a writer it has not discovered yet. A probe, acknowledged,
      // shows that the peer's reader knows this writer.
      flotilla_dds_LinkMessage probe{};
      probe.dst = static_cast<uint32_t>(host * c_.robots_per_host);
      probe.type = kProbe;
      probe.sent_wall_ns = WallNs();
      Write(it->second.w.get(), &probe, "link probe");
    }
    CachedWriter& c = it->second;
    c.last_use = ++use_;
    if (!c.matched) {
      c.matched = bus::MatchedReaders(c.w.get()) > 0 && dds_wait_for_acks(c.w.get(), 0) == DDS_RETCODE_OK;
    }
    return c.matched ? c.w.get() : relay_w_.get();
  }
  // Drops the least recently used writer that no current contact needs.
  void Evict() {
    auto victim = link_w_.end();
    for (auto i = link_w_.begin(); i != link_w_.end(); ++i) {
      if (!InUse(i->first) && (victim == link_w_.end() || i->second.last_use < victim->second.last_use)) victim = i;
    }
    if (victim != link_w_.end()) link_w_.erase(victim);
  }
  bool InUse(int host) const {
    for (const Robot& r : robots_) {
      for (const Port& p : r.ports) {
        if (p.contact != 0 && static_cast<int>(p.peer) / c_.robots_per_host == host) return true;
      }
    }
    return false;
  }

  template <typename F>
  void Handle(int r, F&& f) {
    Robot& robot = robots_[r];
    Effects out;
    f(robot.c, out);
    const int64_t now = Now();
    const uint32_t id = robot.c.id();
    for (const Effects::Applied& ap : out.applied) {
      flotilla_dds_RuleEvent e{};
      e.robot = id;
      e.txn = ap.txn;
      e.kind = static_cast<uint8_t>(ap.kind);
      e.rule = ap.rule;
      e.swapped = ap.swapped;
      e.coordinator = ap.coordinator;
      e.slot = static_cast<uint8_t>(ap.slot);
      e.peer = robot.ports[ap.slot].peer;
      e.before_a = ap.before.a;
      e.before_n = ap.before.n;
      e.after_a = ap.after.a;
      e.after_n = ap.after.n;
      e.sim_time_ns = now;
      e.seq = ++event_seq_;
      ++stats_.halves;
      WriteEvent(e);
    }
    for (const Effects::Reset& x : out.resets) {
      flotilla_dds_RuleEvent e{};
      e.robot = id;
      e.kind = bus::kResetEvent;
      e.before_a = x.before.a;
      e.before_n = x.before.n;
      e.sim_time_ns = now;
      e.seq = ++event_seq_;
      spdlog::info("robot {} takes its initial label again (it was ({},{}))", id, x.before.a, x.before.n);
      WriteEvent(e);
    }
    for (const Effects::Send& s : out.sends) {
      Port& p = robot.ports[s.slot];
      if (p.contact == 0) continue;  // no latch: the message goes nowhere
      ++stats_.messages_sent;
      const int peer_host = static_cast<int>(p.peer) / c_.robots_per_host;
      for (double t : p.dir.Send(ToS(now), robot.rng)) {
        flotilla_dds_LinkMessage m{};
        m.dst = p.peer;
        m.dst_slot = static_cast<uint8_t>(p.peer_slot);
        m.src = id;
        m.src_slot = static_cast<uint8_t>(s.slot);
        m.contact = p.contact;
        m.deliver_ns = ToNs(t);
        m.delay_ns = m.deliver_ns - now;
        m.seq = ++send_seq_[peer_host];
        m.type = static_cast<uint8_t>(s.msg.type);
        m.kind = static_cast<uint8_t>(s.msg.kind);
        m.txn = s.msg.txn;
        m.label_a = s.msg.label.a;
        m.label_h = s.msg.label.h;
        m.rule = s.msg.rule;
        m.swapped = s.msg.swapped;
        m.reason = static_cast<uint8_t>(s.msg.reason);
        m.lock = s.msg.lock;
        m.sent_wall_ns = WallNs();
        m.round = vt_round_;
        if (peer_host == c_.host) {
          // A robot of this process (scaling mode): handed over in memory,
          // as composable nodes do; the emulated link still sets its arrival.
          // (Cyclone would also deadlock writing to this reader from its own
          // listener.)
          OnLink(m);
          continue;
        }
        spdlog::trace("robot {}:{} sends type {} kind {} txn {:x} reason {} to {}:{} over contact {}", id, s.slot,
                      m.type, m.kind, m.txn, m.reason, m.dst, m.dst_slot, m.contact);
        const dds_entity_t w = LinkWriter(peer_host);
        if (w == relay_w_.get()) ++stats_.relayed;
        if (Write(w, &m, "link message") && c_.virtual_time) {
          ++links_to_[static_cast<size_t>(peer_host)];
          round_sent_ns_ = std::min(round_sent_ns_, m.deliver_ns);
        }
      }
    }
    const bool unlink_done = std::any_of(out.applied.begin(), out.applied.end(), [](const Effects::Applied& ap) {
      return ap.kind == TxnKind::kUnlink && !ap.coordinator;
    });
    for (const Effects::Latch& l : out.latches) {
      const Port& p = robot.ports[l.slot];
      if (p.contact == 0) continue;
      flotilla_dds_LatchRequest q{};
      q.robot = id;
      q.slot = static_cast<uint8_t>(l.slot);
      q.contact = p.contact;
      q.keep = l.keep;
      q.reason = l.keep ? 0 : (unlink_done ? 1 : 2);
      q.sim_time_ns = now;
      if (Write(request_w_.get(), &q, "latch request")) ++requests_out_;
    }
    for (const Effects::Timer& t : out.timers) timers_.push({now + ToNs(t.delay_s), seq_++, r, t.id});
    robot.dirty = true;
  }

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
  bool MayAnnounce(int64_t start) {
    if (WritersMatched()) return true;
    if (ToS(WallNs() - start) < c_.observer_wait_s + 1) return false;
    spdlog::warn("after {:.0f} s, rule events reach {} readers, not the world and {} monitors: the robots announce "
                 "themselves anyway",
                 c_.observer_wait_s + 1, bus::MatchedReaders(event_w_.get()), c_.observers);
    return true;
  }

  void PublishStatus(int r) {
    Robot& robot = robots_[r];
    flotilla_dds_RobotStatus s{};
    s.robot_id = robot.c.id();
    s.label_a = robot.c.label().a;
    s.label_n = static_cast<uint8_t>(robot.c.label().n);
    for (int k = 0; k < 8; ++k) s.peer[k] = bus::kNoRobot;
    for (size_t k = 1; k < robot.ports.size() && k <= 8; ++k) {
      const Port& p = robot.ports[k];
      if (p.contact == 0) continue;
      s.latched_mask = static_cast<uint8_t>(s.latched_mask | (1u << (k - 1)));
      if (robot.c.bonded(static_cast<int>(k))) s.bonded_mask = static_cast<uint8_t>(s.bonded_mask | (1u << (k - 1)));
      s.peer[k - 1] = p.peer;
      s.peer_slot[k - 1] = static_cast<uint8_t>(p.peer_slot);
    }
    s.bus_hop_us = last_bus_hop_us_;
    s.connectors = static_cast<uint16_t>(robot.ports.size() - 1);
    s.sim_time_ns = Now();
    s.seq = ++robot.status_seq;
    s.busy = robot.c.busy();
    s.committed = static_cast<uint32_t>(robot.c.counters().committed);
    s.aborted = static_cast<uint32_t>(robot.c.counters().aborted);
    Write(status_w_.get(), &s, "robot status");
    robot.dirty = false;
  }

  // Rule events are durable (idl/README.md): one written while the world's
  // reader is not matched (a process stopped past the world's lease) reaches
  // it when it is matched again.
  void WriteEvent(const flotilla_dds_RuleEvent& e) {
    if (Write(event_w_.get(), &e, e.kind == bus::kResetEvent ? "label reset" : "rule event")) ++events_out_;
  }

  bool Write(dds_entity_t w, const void* sample, const char* what) {
    const dds_return_t rc = dds_write(w, sample);
    if (rc != DDS_RETCODE_OK) spdlog::warn("cannot write a {}: {}", what, dds_strretcode(rc));
    return rc == DDS_RETCODE_OK;
  }

  void Finish() {
    stats_.handoffs = handoffs_.load();
    stats_.rejected = rejected_.counts();
    for (const Robot& r : robots_) {
      const ControllerCounters& k = r.c.counters();
      stats_.counters.offers += k.offers;
      stats_.counters.committed += k.committed;
      stats_.counters.aborted += k.aborted;
      stats_.counters.no_rule += k.no_rule;
      stats_.counters.busy_rejects += k.busy_rejects;
      stats_.counters.timeout_releases += k.timeout_releases;
      stats_.counters.lost_latches += k.lost_latches;
      stats_.counters.lock_failed += k.lock_failed;
    }
  }

  const HostConfig c_;
  bus::Participant pp_;
  int hosts_ = 0, first_ = 0, count_ = 0;
  std::vector<Robot> robots_;
  bus::Entity clock_r_, latch_r_, link_r_, status_w_, request_w_, event_w_, relay_w_, ws_, wake_;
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
  bus::Senders clock_s_, latch_s_, link_s_, roster_s_;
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

}  // namespace

StatusOr<std::unique_ptr<RobotHost>> RobotHost::Create(const HostConfig& config) {
  if (!config.rules || config.modules <= 0 || config.robots_per_host <= 0 ||
      config.host * config.robots_per_host >= config.modules) {
    return Status::InvalidArgument("host " + std::to_string(config.host) + " holds no robot of a swarm of " +
                                   std::to_string(config.modules));
  }
  auto pp = bus::Participant::Create(config.domain,
                                     {config.liveliness_lease_s, {bus::Role::kAgent, config.run_id, config.host},
                                      config.security});
  if (!pp.ok()) return pp.status();
  auto host = std::make_unique<Host>(config, std::move(pp).value());
  if (Status st = host->Init(); !st.ok()) return st;
  return std::unique_ptr<RobotHost>(std::move(host));
}

}  // namespace flotilla::agent
