#include "world/world_host.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <queue>
#include <set>

#include "agent/sample_checks.h"
#include "agent/sample_limits.h"
#include "agent/sim_clock.h"
#include "idl/bus.h"
#include "idl/control_auth.h"
#include "idl/host_clock.h"
#include "idl/rejections.h"
#include "idl/sender.h"
#include "world/latch_table.h"
#include "world/run_recorder.h"

namespace flotilla::world {

namespace {

constexpr int64_t kClockPeriodNs = 10'000'000;    // clock samples, wall
constexpr int64_t kStatusPeriodNs = 200'000'000;  // world status, wall
constexpr int64_t kMaxCatchUpNs = 20'000'000;     // environment steps between serving the bus, wall
constexpr int64_t kMaxWaitNs = 10'000'000;

int64_t ToNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }
double ToS(int64_t ns) { return static_cast<double>(ns) * 1e-9; }

class Host final : public WorldHost {
 public:
  Host(const WorldConfig& c, bus::Participant pp, std::unique_ptr<Environment> env)
      : c_(c), pp_(std::move(pp)), env_(std::move(env)), table_(*c.target, c.modules),
        recorder_(*c.rules, c.modules, true), hosts_((c.modules + c.robots_per_host - 1) / c.robots_per_host),
        seen_(c.modules, 0), limits_(*c.rules, c.modules), self_(pp_.guid()), host_pp_(hosts_),
        event_seq_(hosts_) {
    if (c.control_key) control_.emplace(*c.control_key);
  }
  // The relay listener reads this host's writers: it must stop first.
  ~Host() override {
    if (relay_r_) dds_set_listener(relay_r_.get(), nullptr);
  }

  Status Init() {
    const std::vector<std::string> none, world = {bus::kWorldPartition};
    struct Want {
      bus::Entity* e;
      bus::Topic t;
      bool writer;
      const std::vector<std::string>* parts;
    };
    for (const Want& w : {Want{&clock_w_, bus::Topic::kClock, true, &none},
                          Want{&info_w_, bus::Topic::kRunInfo, true, &none},
                          Want{&loss_w_, bus::Topic::kRuleEvent, true, &world},
                          Want{&wstatus_w_, bus::Topic::kWorldStatus, true, &none},
                          Want{&pose_w_, bus::Topic::kPose, true, &none},
                          Want{&roster_w_, bus::Topic::kRoster, true, &none},
                          Want{&status_r_, bus::Topic::kRobotStatus, false, &none},
                          Want{&control_r_, bus::Topic::kRunControl, false, &none},
                          Want{&request_r_, bus::Topic::kLatchRequest, false, &world},
                          Want{&event_r_, bus::Topic::kRuleEvent, false, &world},
                          Want{&relay_r_, bus::Topic::kLink, false, &world},
                          Want{&info_r_, bus::Topic::kRunInfo, false, &none}}) {
      auto e = w.writer ? pp_.Writer(w.t, *w.parts) : pp_.Reader(w.t, *w.parts);
      if (!e.ok()) return e.status();
      *w.e = std::move(e).value();
    }
    for (int h = 0; h < hosts_; ++h) {
      auto w = pp_.Writer(bus::Topic::kLatchState, {bus::HostPartition(h)});
      if (!w.ok()) return w.status();
      latch_w_.push_back(std::move(w).value());
      auto l = pp_.Writer(bus::Topic::kLink, {bus::HostPartition(h)});
      if (!l.ok()) return l.status();
      relay_w_.push_back(std::move(l).value());
    }
    if (c_.virtual_time) {
      auto g = pp_.Writer(bus::Topic::kTimeGrant, none);
      if (!g.ok()) return g.status();
      grant_w_ = std::move(g).value();
      auto r = pp_.Reader(bus::Topic::kTimeReport, world);
      if (!r.ok()) return r.status();
      report_r_ = std::move(r).value();
      report_s_ = bus::Senders(report_r_.get());
      vt_.hosts.assign(static_cast<size_t>(hosts_), {});
      for (VirtualTime::HostRound& h : vt_.hosts) h.links_to.assign(static_cast<size_t>(hosts_), 0);
      vt_.links_to.assign(static_cast<size_t>(hosts_), 0);
      vt_.latches_to.assign(static_cast<size_t>(hosts_), 0);
      vt_.requests_in.assign(static_cast<size_t>(hosts_), 0);
      vt_.events_in.assign(static_cast<size_t>(hosts_), 0);
    }
    status_s_ = bus::Senders(status_r_.get());
    control_s_ = bus::Senders(control_r_.get());
    request_s_ = bus::Senders(request_r_.get());
    event_s_ = bus::Senders(event_r_.get());
    relay_s_ = bus::Senders(relay_r_.get());
    info_s_ = bus::Senders(info_r_.get());
    // Relayed link messages are forwarded where they arrive, on Cyclone's
    // receive thread: the main loop may be busy stepping the environment,
    // and a relayed hop should cost the bus only.
    dds_listener_t* listener = dds_create_listener(this);
    dds_lset_data_available(listener, &Host::OnRelayData);
    const dds_return_t lrc = dds_set_listener(relay_r_.get(), listener);
    dds_delete_listener(listener);
    if (lrc != DDS_RETCODE_OK) return Status::Unavailable("cannot listen for relayed links");
    PublishRunInfo();
    ws_ = bus::Entity(dds_create_waitset(pp_.get()));
    for (const bus::Entity* r : {&status_r_, &control_r_, &request_r_, &event_r_, &info_r_, &report_r_}) {
      if (!*r) continue;  // the reports: virtual time only
      const dds_entity_t rc = dds_create_readcondition(r->get(), DDS_ANY_STATE);
      if (rc < 0 || dds_waitset_attach(ws_.get(), rc, 0) != DDS_RETCODE_OK) {
        return Status::Unavailable("cannot wait on the bus");
      }
    }
    return Status::Ok();
  }

  WorldReport Run(const std::atomic<bool>& stop) override {
    const int64_t start = bus::MonotonicNs();
    // Discovery: every robot's status seen, and every endpoint matched both ways.
    int64_t last_clock = 0, last_status = 0, last_pose = 0, last_progress = start;
    for (;;) {
      if (stop.load() || stop_requested_) return Finish(WorldEnd::kStopped);
      dds_waitset_wait(ws_.get(), nullptr, 0, kMaxWaitNs);
      TakeStatus();
      TakeControl();
      TakeRunInfo();
      if (!r_.conflict.empty()) {
        spdlog::error("{}", r_.conflict);
        return Finish(WorldEnd::kConflict);
      }
      const int64_t wall = bus::MonotonicNs();
      if (Discovered()) break;
      if (wall - last_progress > 5'000'000'000) {
        spdlog::info("discovery after {:.0f} s: {}", ToS(wall - start), DiscoveryProgress());
        last_progress = wall;
      }
      if (wall - last_clock > 10 * kClockPeriodNs) {
        PublishClock(0, 0);
        last_clock = wall;
      }
      if (wall - last_status > kStatusPeriodNs) {
        PublishWorldStatus(0, 0);
        last_status = wall;
      }
      if (ToS(wall - start) > c_.discovery_timeout_s) {
        for (int i = 0; i < c_.modules; ++i) {
          if (!seen_[i]) r_.undiscovered.push_back(i);
        }
        spdlog::error("{} of {} robots discovered in {:.0f} s", discovered_, c_.modules, c_.discovery_timeout_s);
        return Finish(WorldEnd::kNotDiscovered);
      }
    }
    r_.discovery_wall_s = ToS(bus::MonotonicNs() - start);
    spdlog::info("{} robots discovered in {:.2f} s; clock starts at {}x", c_.modules, r_.discovery_wall_s,
                 c_.real_time_factor);

    // Running. Every process is bound to its participant now; the relay
    // listener reads those bindings from here on.
    bound_.store(true, std::memory_order_release);
    PublishRoster();
    epoch_ = bus::MonotonicNs();
    clock_ = {epoch_, 0, c_.real_time_factor};
    running_ = true;
    if (c_.virtual_time) return RunVirtual(stop);
    double next_sample = 0;
    std::vector<Touch> touches;
    for (;;) {
      const int64_t wall = bus::MonotonicNs();
      const int64_t now = Now(wall);
      // The environment's events and the latch deadlines due, in time order;
      // for at most kMaxCatchUpNs of wall time, so that the bus is served
      // even when the environment is slower than the clock.
      bool behind = false;
      for (int n = 1;; ++n) {
        if ((n & 63) == 0 && bus::MonotonicNs() - wall > kMaxCatchUpNs) {
          behind = true;
          break;
        }
        if (NextWorldEvent() > now) break;
        StepWorldEvent(touches);
      }
      // An environment slower than the clock (a large tank at a high
      // factor) falls behind it: say so once, with the cure.
      if (behind && !lag_warned_ && sim_ < now - ToNs(1.0)) {
        spdlog::warn("the environment runs {:.1f} s (simulated) behind the clock: lower the real-time factor",
                     ToS(now - sim_));
        lag_warned_ = true;
      }
      if (!behind) sim_ = now;
      TakeRequests();
      TakeEvents();
      TakeStatus();
      TakeControl();
      TakeRunInfo();
      Track();
      Sample(next_sample);
      const int target = TargetYield();
      if (target > 0 && table_.assemblies().yield() >= target) return Finish(WorldEnd::kTargetYield);
      if (c_.time_limit_s > 0 && ToS(sim_) >= c_.time_limit_s) return Finish(WorldEnd::kTimeLimit);
      if (stop.load() || stop_requested_) return Finish(WorldEnd::kStopped);
      const uint8_t state = paused_ ? bus::kPaused : bus::kRunning;
      // A new segment of the clock is announced at once, but only once the
      // environment stands at its start, so that a paused status tells the
      // time the run stands still at.
      const bool announce = clock_changed_ && (sim_ >= clock_.anchor_sim_ns || behind);
      if (wall - last_clock >= kClockPeriodNs || announce) {
        PublishClock(state, 0);
        last_clock = wall;
      }
      if (wall - last_status >= kStatusPeriodNs || announce) {
        // Paused, but an environment behind the clock still steps up to
        // where it stops: running, as far as anyone watching can tell.
        PublishWorldStatus(paused_ && sim_ < clock_.anchor_sim_ns ? static_cast<uint8_t>(bus::kRunning) : state, 0);
        last_status = wall;
      }
      if (announce) clock_changed_ = false;
      if (wall - last_pose >= pose_period_ns_) {
        PublishPoses();
        last_pose = wall;
      }
      // Sleep until the next event is due, or the bus has something.
      const int64_t next = NextWorldEvent();
      int64_t wait = kMaxWaitNs;
      if (next != INT64_MAX && clock_.rate > 0) {
        wait = std::min<int64_t>(wait, static_cast<int64_t>(static_cast<double>(next - Now(bus::MonotonicNs())) /
                                                            clock_.rate));
      }
      if (wait > 0) dds_waitset_wait(ws_.get(), nullptr, 0, wait);
    }
  }

 private:
  // The yield at each sampling time up to now (simulated).
  void Sample(double& next_sample) {
    const double every = c_.sample_every_s > 0 ? c_.sample_every_s : (c_.time_limit_s > 0 ? c_.time_limit_s / 200 : 10);
    while (ToS(sim_) >= next_sample) {
      r_.sample_time_s.push_back(next_sample);
      r_.sample_yield.push_back(table_.assemblies().yield());
      next_sample += every;
    }
  }

  // Virtual time (agent/PROTOCOL.md, "Virtual time"): rounds. The world
  // steps its own events up to the earliest time a process has something
  // due (stopping at the first that tells a robot something), grants that
  // time with the counts of what each process must have received, waits for
  // every living process's report and for the requests and events it
  // counted, and applies those in the order of their processes.
  WorldReport RunVirtual(const std::atomic<bool>& stop) {
    double next_sample = 0;
    std::vector<Touch> touches;
    int64_t horizon = 0;  // the first round, at 0, has every process report its next event
    int64_t last_clock = 0, last_status = 0, last_pose = 0;
    spdlog::info("virtual time: rounds granted as fast as the processes report");
    const int64_t limit = c_.time_limit_s > 0 ? ToNs(c_.time_limit_s) : INT64_MAX;
    for (;;) {
      // The world's own events up to the horizon (for a bounded wall time,
      // so that the bus is served); a robot told something makes a round
      // at that time.
      const uint64_t told = vt_.latches_written;
      const int64_t wall = bus::MonotonicNs();
      bool more = false;
      for (int n = 1; NextWorldEvent() <= std::min(horizon, limit) && vt_.latches_written == told; ++n) {
        StepWorldEvent(touches);
        if ((n & 63) == 0 && bus::MonotonicNs() - wall > kMaxCatchUpNs) {
          more = true;
          break;
        }
      }
      int64_t at = horizon;
      if (vt_.latches_written != told) {
        at = sim_;
        while (NextWorldEvent() == at) StepWorldEvent(touches);
        more = false;
      }
      if (!more && at > limit) {
        sim_ = std::max(sim_, limit);
        Sample(next_sample);
        return Finish(WorldEnd::kTimeLimit);
      }
      if (!more) sim_ = std::max(sim_, at);
      Sample(next_sample);
      // Between rounds: the bus, the run's controls (a pause holds the next
      // grant), the stop conditions.
      do {
        TakeStatus();
        TakeControl();
        TakeRunInfo();
        Serve(last_clock, last_status, last_pose);
        if (stop.load() || stop_requested_) return Finish(WorldEnd::kStopped);
        if (paused_) dds_waitset_wait(ws_.get(), nullptr, 0, kMaxWaitNs);
      } while (paused_);
      const int target = TargetYield();
      if (target > 0 && table_.assemblies().yield() >= target) return Finish(WorldEnd::kTargetYield);
      if (more) continue;  // the world's own events go on first
      // The round.
      Grant();
      while (!RoundDone()) {
        dds_waitset_wait(ws_.get(), nullptr, 0, kMaxWaitNs);
        TakeReports();
        TakeRequests();
        TakeEvents();
        TakeStatus();
        TakeControl();
        Serve(last_clock, last_status, last_pose);
        if (stop.load() || stop_requested_) return Finish(WorldEnd::kStopped);
      }
      const uint64_t before = vt_.latches_written;
      ApplyRound();
      Track();
      // The next round: at once if a robot was told something, else when
      // the first process has something due.
      horizon = vt_.latches_written != before ? sim_ : ProcessesNext();
    }
  }

  // Clock, status and poses at their wall periods, while rounds go on.
  void Serve(int64_t& last_clock, int64_t& last_status, int64_t& last_pose) {
    const int64_t wall = bus::MonotonicNs();
    if (wall - last_clock >= 10 * kClockPeriodNs) {
      clock_ = {wall, sim_, 0};  // where the rounds stand; robots take time from the grants
      PublishClock(paused_ ? bus::kPaused : bus::kRunning, 0);
      last_clock = wall;
    }
    if (wall - last_status >= kStatusPeriodNs) {
      PublishWorldStatus(paused_ ? bus::kPaused : bus::kRunning, 0);
      last_status = wall;
    }
    if (wall - last_pose >= pose_period_ns_) {
      PublishPoses();
      last_pose = wall;
    }
  }

  // A process takes part in the rounds while one of its robots lives.
  bool Living(int host) const {
    for (int r = host * c_.robots_per_host; r < std::min(c_.modules, (host + 1) * c_.robots_per_host); ++r) {
      if (table_.alive(r)) return true;
    }
    return false;
  }

  void Grant() {
    ++vt_.round;
    std::fill(vt_.links_to.begin(), vt_.links_to.end(), 0);
    for (const VirtualTime::HostRound& h : vt_.hosts) {
      for (size_t k = 0; k < h.links_to.size(); ++k) vt_.links_to[k] += h.links_to[k];
    }
    flotilla_dds_TimeGrant g{};
    g.run_id = c_.run_id;
    g.round = vt_.round;
    g.time_ns = sim_;
    g.links_to._buffer = vt_.links_to.data();
    g.links_to._length = g.links_to._maximum = static_cast<uint32_t>(vt_.links_to.size());
    g.latches_to._buffer = vt_.latches_to.data();
    g.latches_to._length = g.latches_to._maximum = static_cast<uint32_t>(vt_.latches_to.size());
    // A process with nothing new to receive and nothing due by then sits the
    // round out (it decides so from the grant as the world does here): most
    // rounds concern the two robots of one contact.
    for (size_t h = 0; h < vt_.hosts.size(); ++h) {
      VirtualTime::HostRound& x = vt_.hosts[h];
      x.involved = vt_.links_to[h] != x.granted_links || vt_.latches_to[h] != x.granted_latches || x.next_ns <= sim_;
      if (!x.involved) continue;
      x.granted_links = vt_.links_to[h];
      x.granted_latches = vt_.latches_to[h];
    }
    if (const dds_return_t rc = dds_write(grant_w_.get(), &g); rc != DDS_RETCODE_OK) {
      spdlog::warn("cannot write a time grant: {}", dds_strretcode(rc));
    }
  }

  // Every living process has reported this round, and its requests and
  // events of it are in.
  bool RoundDone() const {
    for (int h = 0; h < hosts_; ++h) {
      const VirtualTime::HostRound& x = vt_.hosts[static_cast<size_t>(h)];
      if (!Living(h) || !x.involved) continue;
      if (x.round < vt_.round || vt_.requests_in[static_cast<size_t>(h)] < x.requests ||
          vt_.events_in[static_cast<size_t>(h)] < x.events) {
        return false;
      }
    }
    return true;
  }

  void TakeReports() {
    bus::TakeLoaned<flotilla_dds_TimeReport>(report_r_.get(), [&](const flotilla_dds_TimeReport& s,
                                                               const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (s.run_id != c_.run_id) {
        rejected_.Count("time report", "of another run");
        return;
      }
      if (const char* why = agent::TimeReportProblem(hosts_, s)) {
        rejected_.Count("time report", why);
        return;
      }
      const bus::Sender* from = report_s_.Of(info.publication_handle);
      const std::optional<dds_guid_t>& bound = host_pp_[s.host];
      if (!from || !bound || !bus::SameParticipant(from->participant, *bound)) {
        rejected_.Count("time report", "not from the process it names");
        return;
      }
      VirtualTime::HostRound& h = vt_.hosts[s.host];
      if (s.round <= h.round || s.round > vt_.round) {
        rejected_.Count("time report", "not of a round granted since its last");
        return;
      }
      h.round = s.round;
      h.next_ns = s.next_ns;
      h.sent_ns = s.sent_ns;
      h.requests = s.requests;
      h.events = s.events;
      std::copy(s.links_to._buffer, s.links_to._buffer + s.links_to._length, h.links_to.begin());
    });
  }

  // The round's rule events, then its latch requests, each in the order of
  // their processes (and, within one, as it wrote them): the same whatever
  // order the bus brought them in.
  void ApplyRound() {
    auto by_host = [&](const auto& a, const auto& b) { return HostOf(a.robot) < HostOf(b.robot); };
    std::stable_sort(vt_.events.begin(), vt_.events.end(), by_host);
    std::stable_sort(vt_.requests.begin(), vt_.requests.end(), by_host);
    for (const flotilla_dds_RuleEvent& e : vt_.events) ApplyEvent(e);
    for (const flotilla_dds_LatchRequest& q : vt_.requests) ApplyRequest(q);
    vt_.events.clear();
    vt_.requests.clear();
  }

  // Virtual time: the rule events taken as the run ends (none normally: a
  // round's are applied at its end).
  void ApplyLateEvents() {
    for (const flotilla_dds_RuleEvent& e : vt_.events) ApplyEvent(e);
    vt_.events.clear();
  }

  // The earliest time a living process has something due: its own next
  // event, or a link message another sent it in this round (one sent
  // earlier is its receiver's next event since).
  int64_t ProcessesNext() const {
    int64_t t = INT64_MAX;
    for (int h = 0; h < hosts_; ++h) {
      if (!Living(h)) continue;
      const VirtualTime::HostRound& x = vt_.hosts[static_cast<size_t>(h)];
      t = std::min(t, x.next_ns);
      if (x.round == vt_.round) t = std::min(t, x.sent_ns);
    }
    return std::max(t, sim_);
  }

  // The environment's next event or the next latch deadline (simulated).
  int64_t NextWorldEvent() const {
    return std::min(ToNs(env_->next_time()), deadlines_.empty() ? INT64_MAX : deadlines_.top().first);
  }
  // Steps the earlier of the two, at its time.
  void StepWorldEvent(std::vector<Touch>& touches) {
    const int64_t te = ToNs(env_->next_time());
    const int64_t td = deadlines_.empty() ? INT64_MAX : deadlines_.top().first;
    sim_ = std::min(te, td);
    if (te <= td) {
      touches.clear();
      if (env_->Step(table_, touches)) ++r_.encounters;
      for (const Touch& x : touches) {
        if (table_.CanOpen(x.a, x.sa, x.b, x.sb)) OpenContact(x);
      }
    } else {
      const uint64_t id = deadlines_.top().second;
      deadlines_.pop();
      const LatchTable::Latch* L = table_.Find(id);
      if (L && !L->bonded) {
        ++r_.timeout_releases;
        ReleaseLatch(id, false);
      }
    }
    Track();
  }
  int64_t Now(int64_t wall) const { return c_.virtual_time ? sim_ : clock_.At(wall); }
  int TargetYield() const {
    // Robots given up come back when their processes are started again
    // (swarm.restart "fresh"): the target stays what the whole swarm allows.
    const int most = (c_.restart ? c_.modules : table_.alive_count()) / c_.target->size();
    return c_.target_yield > 0 ? c_.target_yield : most;
  }

  bool Discovered() {
    if (discovered_ < c_.modules) return false;
    // The run's recording monitors, for a bounded time (a monitor that died
    // does not hold the run back).
    if (static_cast<int>(ready_observers_.size()) < c_.observers) {
      const int64_t wall = bus::MonotonicNs();
      if (robots_seen_at_ == 0) robots_seen_at_ = wall;
      if (ToS(wall - robots_seen_at_) < c_.observer_wait_s) return false;
      if (!observers_warned_) {
        spdlog::warn("{} of {} monitors of the run are ready after {:.0f} s: the clock starts without them",
                     ready_observers_.size(), c_.observers, c_.observer_wait_s);
        observers_warned_ = true;
      }
    }
    // Each process's own readers (observers read every partition, and may
    // have matched first).
    for (int h = 0; h < hosts_; ++h) {
      const std::string part = bus::HostPartition(h);
      if (bus::MatchedReadersNaming(latch_w_[h].get(), part) < 1 ||
          bus::MatchedReadersNaming(relay_w_[h].get(), part) < 1) {
        return false;
      }
    }
    for (const bus::Entity* r : {&request_r_, &event_r_, &relay_r_}) {
      dds_subscription_matched_status_t m{};
      dds_get_subscription_matched_status(r->get(), &m);
      // Rule events: the world's own writer (of bond losses) is one of them.
      const int own = r == &event_r_ ? 1 : 0;
      if (static_cast<int>(m.current_count) < hosts_ + own) return false;
    }
    if (c_.virtual_time) {
      dds_subscription_matched_status_t m{};
      dds_get_subscription_matched_status(report_r_.get(), &m);
      if (static_cast<int>(m.current_count) < hosts_) return false;
      if (bus::MatchedReadersOfWritersTo(grant_w_.get(), status_r_.get()) < hosts_) return false;
    }
    // Clock readers of robots' processes (those that write robot status),
    // not of observers.
    return bus::MatchedReadersOfWritersTo(clock_w_.get(), status_r_.get()) >= hosts_;
  }

  // What discovery still waits for, for the log.
  std::string DiscoveryProgress() const {
    int latch = 0, relay = 0;
    for (int h = 0; h < hosts_; ++h) {
      latch += bus::MatchedReaders(latch_w_[h].get()) >= 1;
      relay += bus::MatchedReaders(relay_w_[h].get()) >= 1;
    }
    auto writers = [](const bus::Entity& r) {
      dds_subscription_matched_status_t m{};
      dds_get_subscription_matched_status(r.get(), &m);
      return static_cast<int>(m.current_count);
    };
    return fmt::format("robots seen {}/{}; processes matched: latch states {}/{}, relay {}/{}, requests {}, "
                       "events {}, relayed links {}, clock {}",
                       discovered_, c_.modules, latch, hosts_, relay, hosts_, writers(request_r_), writers(event_r_),
                       writers(relay_r_), bus::MatchedReaders(clock_w_.get()));
  }

  void OpenContact(const Touch& t) {
    const uint64_t id = table_.Open(t.a, t.sa, t.b, t.sb);
    env_->OnOpened(*table_.Find(id));
    deadlines_.push({sim_ + ToNs(c_.latch_timeout_s), id});
    SendLatch(t.a, t.sa, t.b, t.sb, id, 1);
    SendLatch(t.b, t.sb, t.a, t.sa, id, 1);
  }

  void ReleaseLatch(uint64_t id, bool unlink) {
    auto L = table_.Release(id);
    if (!L) return;
    env_->OnReleased(*L);
    if (L->bonded && !unlink) BondLost(L->a, L->sa, L->b, L->sb);
    SendLatch(L->a, L->sa, L->b, L->sb, id, 3);
    SendLatch(L->b, L->sb, L->a, L->sa, id, 3);
  }

  // A bond released without an unlink rule: into the history, and onto the
  // bus for observers (a RuleEvent of kind 4 from the world), so that a
  // recording holds it too.
  void BondLost(int a, int sa, int b, int sb) {
    recorder_.OnBondLost(ToS(sim_), a, sa, b, sb);
    flotilla_dds_RuleEvent e{};
    e.robot = static_cast<uint32_t>(a);
    e.kind = bus::kBondLostEvent;
    e.slot = static_cast<uint8_t>(sa);
    e.peer = static_cast<uint32_t>(b);
    e.before_n = static_cast<uint16_t>(sb);  // the peer's connector
    e.sim_time_ns = sim_;
    e.seq = ++loss_seq_;
    dds_write(loss_w_.get(), &e);
  }

  // A robot given up, or back fresh in a process started again: for the
  // recordings (the world's own history has it from recorder_).
  void RobotEvent(int robot, uint8_t kind, int64_t sim_ns) {
    flotilla_dds_RuleEvent e{};
    e.robot = static_cast<uint32_t>(robot);
    e.kind = kind;
    e.peer = bus::kNoRobot;
    e.sim_time_ns = sim_ns;
    e.seq = ++loss_seq_;
    dds_write(loss_w_.get(), &e);
  }

  void SendLatch(int robot, int slot, int peer, int peer_slot, uint64_t id, uint8_t state) {
    if (!table_.alive(robot) && state != 3) return;
    flotilla_dds_LatchState s{};
    s.robot = static_cast<uint32_t>(robot);
    s.slot = static_cast<uint8_t>(slot);
    s.peer = static_cast<uint32_t>(peer);
    s.peer_slot = static_cast<uint8_t>(peer_slot);
    s.contact = id;
    s.state = state;
    s.sim_time_ns = sim_;
    const int host = robot / c_.robots_per_host;
    const dds_return_t rc = dds_write(latch_w_[host].get(), &s);
    if (rc == DDS_RETCODE_OK && c_.virtual_time) {
      ++vt_.latches_to[static_cast<size_t>(host)];
      ++vt_.latches_written;
    }
    if (rc != DDS_RETCODE_OK && table_.alive(robot)) {
      spdlog::warn("cannot write a latch state to robot {}: {}", robot, dds_strretcode(rc));
    }
  }

  bool ValidRobot(uint32_t r) const { return r < static_cast<uint32_t>(c_.modules); }
  int HostOf(uint32_t robot) const { return static_cast<int>(robot) / c_.robots_per_host; }

  // Whether a sample about `robot` comes from the participant bound to the
  // process that hosts it; otherwise it is counted under `topic`.
  bool FromRobotsHost(bus::Senders& senders, const dds_sample_info_t& info, uint32_t robot, const char* topic) {
    if (!ValidRobot(robot)) {
      rejected_.Count(topic, "robot out of range");
      return false;
    }
    const bus::Sender* from = senders.Of(info.publication_handle);
    const std::optional<dds_guid_t>& bound = host_pp_[HostOf(robot)];
    if (!from || !bound || !bus::SameParticipant(from->participant, *bound)) {
      rejected_.Count(topic, "not from the process that hosts the robot");
      return false;
    }
    return true;
  }

  // A robot status binds its process's index to the participant that wrote
  // it, the first time, before the clock runs; a second participant that
  // claims the same process is a conflict then, and refused afterwards.
  bool BindStatus(const flotilla_dds_RobotStatus& s, const dds_sample_info_t& info) {
    const bus::Sender* from = status_s_.Of(info.publication_handle);
    if (!from) {
      rejected_.Count("robot status", "unknown writer");
      return false;
    }
    const bus::Identity& id = from->id;
    if (id.role != bus::Role::kAgent || id.run_id != c_.run_id) {
      if (id.role != bus::Role::kUnknown && id.run_id != c_.run_id && id.run_id != 0 && !running_) {
        r_.conflict = fmt::format("DDS domain {1} is in use by another run (id {0}): its {2} process publishes "
                                  "robot {3}'s status; give this run another --domain",
                                  id.run_id, c_.domain, bus::RoleName(id.role), s.robot_id);
      }
      rejected_.Count("robot status", id.run_id != c_.run_id ? "of another run" : "not from an agent");
      return false;
    }
    const int host = HostOf(s.robot_id);
    if (id.host != host) {
      rejected_.Count("robot status", "from a process that does not host the robot");
      return false;
    }
    std::optional<dds_guid_t>& bound = host_pp_[host];
    if (!bound && !running_) bound = from->participant;
    if (bound && running_ && c_.restart && !bus::SameParticipant(*bound, from->participant) && AllGivenUp(host)) {
      spdlog::warn("process {} started again: its robots come back fresh", host);
      {
        std::lock_guard<std::mutex> lock(host_pp_mu_);
        bound = from->participant;
      }
      ++r_.restarts;
      event_seq_[host] = agent::SeqWindow{};  // its rule events count from the start again
      // Its robots start from the initial label: so the history says.
      const int first = host * c_.robots_per_host, last = std::min(c_.modules, first + c_.robots_per_host);
      const int64_t now = Now(bus::MonotonicNs());
      for (int r = first; r < last; ++r) {
        recorder_.OnReset(ToS(now), r);
        RobotEvent(r, bus::kRestartedEvent, now);
      }
      PublishRoster();
    }
    if (!bound || !bus::SameParticipant(*bound, from->participant)) {
      if (!running_) {
        r_.conflict = fmt::format("two participants on DDS domain {} claim process {} of run {}: another run with "
                                  "this run's id, or a stranger; give this run another --domain",
                                  c_.domain, host, c_.run_id);
      }
      rejected_.Count("robot status", "not from the process that hosts the robot");
      return false;
    }
    if (const char* why = agent::StatusProblem(limits_, s)) {
      rejected_.Count("robot status", why);
      return false;
    }
    return true;
  }

  // The run description of another run on this domain (its world, or a
  // replay published there): before the clock runs, a conflict.
  void TakeRunInfo() {
    bus::TakeLoaned<flotilla_dds_RunInfo>(info_r_.get(), [&](const flotilla_dds_RunInfo& s,
                                                             const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      const bus::Sender* from = info_s_.Of(info.publication_handle);
      if (from && bus::SameParticipant(from->participant, self_)) return;
      if (s.run_id == c_.run_id && from && from->id.role == bus::Role::kWorld) {
        if (!running_) {
          r_.conflict = fmt::format("another world of run {} is on DDS domain {}: another run with this run's id; give "
                                    "this run another --domain",
                                    c_.run_id, c_.domain);
        }
        rejected_.Count("run info", "another world of this run");
        return;
      }
      if (!running_) {
        r_.conflict = fmt::format("DDS domain {1} is in use by another run (id {0}); give this run another --domain",
                                  s.run_id, c_.domain);
      }
      if (!foreign_warned_) {
        spdlog::warn("another run (id {}) appeared on DDS domain {}: its samples are refused", s.run_id, c_.domain);
        foreign_warned_ = true;
      }
      rejected_.Count("run info", "of another run");
    });
  }

  // Latch requests: applied as they come in real time; in virtual time
  // counted and kept for the end of the round.
  void TakeRequests() {
    bus::TakeAll<flotilla_dds_LatchRequest>(
        request_r_.get(), [&](const flotilla_dds_LatchRequest& q, const dds_sample_info_t& info) {
          if (!info.valid_data || !FromRobotsHost(request_s_, info, q.robot, "latch request")) return;
          if (c_.virtual_time) ++vt_.requests_in[static_cast<size_t>(HostOf(q.robot))];
          if (const char* why = agent::LatchRequestProblem(limits_, q)) {
            rejected_.Count("latch request", why);
            return;
          }
          if (c_.virtual_time) {
            vt_.requests.push_back(q);
          } else {
            ApplyRequest(q);
          }
        });
  }

  void ApplyRequest(const flotilla_dds_LatchRequest& q) {
    if (!table_.alive(static_cast<int>(q.robot))) return;
    const int robot = static_cast<int>(q.robot);
    const LatchTable::Latch* L = table_.At(robot, q.slot);
    if (!L || L->id != q.contact) return;  // an old contact's word
    if (!q.keep) {
      ReleaseLatch(q.contact, q.reason == 1);
      return;
    }
    switch (table_.Keep(robot, q.slot, q.contact)) {
      case LatchTable::KeepResult::kBonded: {
        const LatchTable::Latch B = *table_.Find(q.contact);
        env_->OnBonded(B);
        SendLatch(B.a, B.sa, B.b, B.sb, B.id, 2);
        SendLatch(B.b, B.sb, B.a, B.sa, B.id, 2);
        break;
      }
      case LatchTable::KeepResult::kCannotBond: ReleaseLatch(q.contact, false); break;
      default: break;
    }
  }

  // Link messages a robot sent before its own writer to the peer's process
  // was matched (or every one, under hub discovery): forwarded on the peer's
  // partition. This runs on Cyclone's receive thread and touches only what
  // never changes after Init; the receiver drops what its latch no longer
  // carries, as it does for direct messages.
  static void OnRelayData(dds_entity_t reader, void* arg) {
    Host* h = static_cast<Host*>(arg);
    bus::TakeAll<flotilla_dds_LinkMessage>(reader, [&](const flotilla_dds_LinkMessage& m,
                                                       const dds_sample_info_t& info) {
      if (!info.valid_data || !h->RelayAllowed(m, info)) return;
      h->relayed_.fetch_add(1, std::memory_order_relaxed);
      const dds_return_t rc = dds_write(h->relay_w_[m.dst / h->c_.robots_per_host].get(), &m);
      if (rc != DDS_RETCODE_OK) spdlog::warn("cannot relay a link message: {}", dds_strretcode(rc));
    });
  }

  // On the relay listener's thread: a link message is forwarded only from
  // the process that hosts its sender, once the processes are bound, and
  // only between robots and connectors of the swarm; the receiver checks
  // the rest.
  bool RelayAllowed(const flotilla_dds_LinkMessage& m, const dds_sample_info_t& info) {
    if (!bound_.load(std::memory_order_acquire)) {
      rejected_.Count("link (relay)", "before the clock runs");
      return false;
    }
    if (const char* why = agent::RelayProblem(limits_, m)) {
      rejected_.Count("link (relay)", why);
      return false;
    }
    const bus::Sender* from = relay_s_.Of(info.publication_handle);
    std::optional<dds_guid_t> bound;
    {
      std::lock_guard<std::mutex> lock(host_pp_mu_);  // a restart rebinds it on the main thread
      bound = host_pp_[HostOf(m.src)];
    }
    if (!from || !bound || !bus::SameParticipant(from->participant, *bound)) {
      rejected_.Count("link (relay)", "not from the process that hosts the sender");
      return false;
    }
    return true;
  }

  // A robot's half of a rule, or its reset: from its process, in order, and
  // with labels and connectors the ruleset can produce.
  bool EventHolds(const flotilla_dds_RuleEvent& e) {
    if (const char* why = agent::RuleEventProblem(limits_, e)) {
      rejected_.Count("rule event", why);
      return false;
    }
    // Simulated time moves on while an event travels; one from before the
    // run, or from further ahead than a bus hop can explain, is not this
    // run's.
    const int64_t ahead = ToNs(std::max(60.0, 30 * factor_));
    if (e.sim_time_ns < 0 || e.sim_time_ns > Now(bus::MonotonicNs()) + ahead) {
      rejected_.Count("rule event", "time out of the run");
      return false;
    }
    // From the process that hosts the robot (FromRobotsHost): a repeat is
    // its durable history, delivered again after a new match.
    if (!event_seq_[HostOf(e.robot)].Accept(e.seq)) {
      ++r_.events_redelivered;
      return false;
    }
    return true;
  }

  void TakeEvents() {
    bus::TakeAll<flotilla_dds_RuleEvent>(event_r_.get(), [&](const flotilla_dds_RuleEvent& e,
                                                             const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      // The world's own bond losses, for observers.
      if (const bus::Sender* from = event_s_.Of(info.publication_handle);
          from && bus::SameParticipant(from->participant, self_)) {
        return;
      }
      if (!FromRobotsHost(event_s_, info, e.robot, "rule event")) return;
      if (c_.virtual_time) ++vt_.events_in[static_cast<size_t>(HostOf(e.robot))];
      if (!EventHolds(e)) return;
      if (c_.virtual_time) {
        vt_.events.push_back(e);
      } else {
        ApplyEvent(e);
      }
    });
  }

  void ApplyEvent(const flotilla_dds_RuleEvent& e) {
    if (e.kind == bus::kResetEvent) {
      recorder_.OnReset(ToS(e.sim_time_ns), static_cast<int>(e.robot));
      return;
    }
    const agent::Effects::Applied ap = agent::AppliedOf(e);
    const int peer = static_cast<int>(e.peer);
    recorder_.OnApplied(static_cast<int>(e.robot), peer, ap, ToS(e.sim_time_ns), table_.assemblies());
  }

  void TakeStatus() {
    bus::TakeAll<flotilla_dds_RobotStatus>(status_r_.get(), [&](const flotilla_dds_RobotStatus& s,
                                                                const dds_sample_info_t& info) {
      if (!ValidRobot(s.robot_id)) {
        rejected_.Count("robot status", "robot out of range");
        return;
      }
      const int robot = static_cast<int>(s.robot_id);
      if (info.valid_data && !BindStatus(s, info)) return;
      if (!info.valid_data && info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED) {
        // A dispose names its writer: only the robot's own process may.
        const bus::Sender* from = status_s_.Of(info.publication_handle);
        const std::optional<dds_guid_t>& bound = host_pp_[HostOf(s.robot_id)];
        if (from && (!bound || !bus::SameParticipant(from->participant, *bound))) {
          rejected_.Count("robot status", "disposed by a process that does not host the robot");
          return;
        }
      }
      if (info.valid_data) {
        if (!seen_[robot]) {
          seen_[robot] = 1;
          ++discovered_;
        }
        if (running_ && !table_.alive(robot) && info.instance_state == DDS_IST_ALIVE) {
          // Its lease ran out (a starved process), but it lives.
          spdlog::warn("robot {} is back", robot);
          table_.Revive(robot);
          r_.revived.push_back(robot);
        }
        return;
      }
      // Before the clock runs a robot cannot hold a latch; one that is gone
      // (its process died or stopped) is unseen again, so that the clock
      // never starts without it: the discovery waits for its return.
      if (!running_ && info.instance_state != DDS_IST_ALIVE && seen_[robot]) {
        spdlog::warn("robot {} was lost before the start", robot);
        seen_[robot] = 0;
        --discovered_;
        return;
      }
      if (running_ && info.instance_state != DDS_IST_ALIVE && seen_[robot] && table_.alive(robot)) {
        // Liveliness lost (the process died) or the robot left.
        spdlog::warn("robot {} is gone: its latches are released", robot);
        r_.dead.push_back(robot);
        const int64_t now = Now(bus::MonotonicNs());
        recorder_.OnDeath(ToS(now), robot);
        RobotEvent(robot, bus::kGivenUpEvent, now);
        for (const LatchTable::Latch& L : table_.Kill(robot)) {
          ++r_.released_on_death;
          env_->OnReleased(L);
          if (L.bonded) BondLost(L.a, L.sa, L.b, L.sb);
          SendLatch(L.a, L.sa, L.b, L.sb, L.id, 3);
          SendLatch(L.b, L.sb, L.a, L.sa, L.id, 3);
        }
      }
    });
  }

  void TakeControl() {
    bus::TakeAll<flotilla_dds_RunControl>(control_r_.get(), [&](const flotilla_dds_RunControl& s,
                                                                const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (s.run_id != c_.run_id) {
        rejected_.Count("run control", "of another run");
        return;
      }
      const bus::Sender* from = control_s_.Of(info.publication_handle);
      if (!from || (from->id.role != bus::Role::kLauncher && from->id.role != bus::Role::kMonitor)) {
        rejected_.Count("run control", "not from the launcher or a monitor");
        return;
      }
      if (!control_) {
        rejected_.Count("run control", "the world has no control key");
        return;
      }
      if (const char* why = control_->Check(from->participant, s)) {
        rejected_.Count("run control", why);
        return;
      }
      if (s.command == bus::kObserverReady) {
        std::array<uint8_t, 16> id{};
        std::memcpy(id.data(), from->participant.v, id.size());
        if (ready_observers_.insert(id).second) spdlog::info("a monitor of the run is ready");
      }
      OnCommand(s);
    });
  }

  // Pause, resume and a new factor start a new segment of the clock where
  // it stands now; the next clock sample (written at once) tells every robot.
  void OnCommand(const flotilla_dds_RunControl& s) {
    const int64_t wall = bus::MonotonicNs();
    switch (s.command) {
      case bus::kStop: stop_requested_ = true; return;
      case bus::kObserverReady: return;
      case bus::kPause:
        if (!running_ || paused_) return;
        paused_ = true;
        clock_ = clock_.Then(wall, 0);
        spdlog::info("paused at {:.3f} s simulated", ToS(clock_.anchor_sim_ns));
        break;
      case bus::kResume:
        if (!running_ || !paused_) return;
        paused_ = false;
        clock_ = clock_.Then(wall, factor_);
        spdlog::info("resumed at {:.3f} s simulated, {}x", ToS(clock_.anchor_sim_ns), factor_);
        break;
      case bus::kSetFactor:
        if (!(s.real_time_factor > 0) || !(s.real_time_factor <= bus::kMaxRealTimeFactor)) {
          spdlog::warn("ignored a real-time factor of {} (it lies in (0, {}])", s.real_time_factor,
                       bus::kMaxRealTimeFactor);
          return;
        }
        factor_ = s.real_time_factor;
        if (running_ && !paused_) clock_ = clock_.Then(wall, factor_);
        spdlog::info("real-time factor {}x", factor_);
        break;
      default: spdlog::warn("ignored an unknown run command {}", s.command); return;
    }
    // The environment may have run ahead of the new segment's start while
    // catching up; time must not go back for it.
    if (clock_.anchor_sim_ns < sim_) clock_.anchor_sim_ns = sim_;
    clock_changed_ = true;
  }

  void Track() {
    const int y = table_.assemblies().yield();
    if (y > 0 && r_.first_target_time_s < 0) r_.first_target_time_s = ToS(sim_);
    const int most = table_.alive_count() / c_.target->size();
    if (most > 0 && y >= most && r_.max_yield_time_s < 0) r_.max_yield_time_s = ToS(sim_);
  }

  // Every robot of process `host` given up for dead: its slot may be taken
  // by the process started again.
  bool AllGivenUp(int host) const {
    const int first = host * c_.robots_per_host, last = std::min(c_.modules, first + c_.robots_per_host);
    for (int r = first; r < last; ++r) {
      if (table_.alive(r)) return false;
    }
    return true;
  }

  // Who hosts each process, for agents and monitors (before the first
  // running clock sample, so that it is there before any link message).
  void PublishRoster() {
    for (int h = 0; h < hosts_; ++h) {
      flotilla_dds_Roster r{};
      r.run_id = c_.run_id;
      r.host = static_cast<uint32_t>(h);
      std::memcpy(r.participant, host_pp_[h]->v, sizeof r.participant);
      if (const dds_return_t rc = dds_write(roster_w_.get(), &r); rc != DDS_RETCODE_OK) {
        spdlog::warn("cannot write the roster: {}", dds_strretcode(rc));
      }
    }
  }

  void PublishRunInfo() {
    flotilla_dds_RunInfo info{};
    info.run_id = c_.run_id;
    info.plan._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(c_.run_info.data()));
    info.plan._length = info.plan._maximum = static_cast<uint32_t>(c_.run_info.size());
    info.plan._release = false;
    if (const dds_return_t rc = dds_write(info_w_.get(), &info); rc != DDS_RETCODE_OK) {
      spdlog::warn("cannot write the run's description: {}", dds_strretcode(rc));
    }
  }

  void PublishClock(uint8_t state, uint8_t reason) {
    flotilla_dds_Clock k{};
    k.run_id = c_.run_id;
    k.sim_time_ns = running_ ? Now(bus::MonotonicNs()) : 0;
    k.real_time_factor = factor_;
    k.anchor_wall_ns = clock_.anchor_wall_ns;
    k.anchor_sim_ns = clock_.anchor_sim_ns;
    k.boot_id_hi = boot_.first;
    k.boot_id_lo = boot_.second;
    k.state = state;
    k.reason = reason;
    k.robots_alive = static_cast<uint32_t>(table_.alive_count());
    dds_write(clock_w_.get(), &k);
  }

  void PublishWorldStatus(uint8_t state, uint8_t reason) {
    flotilla_dds_WorldStatus s{};
    s.run_id = c_.run_id;
    s.sim_time_ns = sim_;
    s.state = state;
    s.reason = reason;
    s.real_time_factor = factor_;
    s.robots_expected = static_cast<uint32_t>(c_.modules);
    s.robots_discovered = static_cast<uint32_t>(discovered_);
    s.robots_alive = static_cast<uint32_t>(table_.alive_count());
    s.yield = static_cast<uint32_t>(table_.assemblies().yield());
    s.max_yield = static_cast<uint32_t>(TargetYield());
    s.encounters = r_.encounters;
    s.contacts = table_.contacts();
    s.links = table_.links();
    s.unlinks = table_.unlinks();
    s.wrong_structures = table_.assemblies().wrong_structures();
    s.bonds_lost = recorder_.bonds_lost();
    s.timeout_releases = r_.timeout_releases;
    s.stale_firings = recorder_.stale_firings();
    s.label_resets = recorder_.resets();
    s.halves = recorder_.halves();
    dds_write(wstatus_w_.get(), &s);
  }

  // Spatial worlds: every body's pose, for monitors (best effort), in
  // blocks of robots.
  void PublishPoses() {
    if (!env_->Poses(poses_)) return;
    const int64_t wall = bus::MonotonicNs();
    for (size_t first = 0; first < poses_.size(); first += bus::kPoseBlock) {
      flotilla_dds_PoseBlock b{};
      b.first_robot = static_cast<uint32_t>(first);
      b.count = static_cast<uint16_t>(std::min<size_t>(bus::kPoseBlock, poses_.size() - first));
      b.sim_time_ns = sim_;
      b.wall_ns = wall;
      for (int k = 0; k < b.count; ++k) {
        b.x_m[k] = poses_[first + k].x_m;
        b.y_m[k] = poses_[first + k].y_m;
        b.yaw_rad[k] = poses_[first + k].yaw_rad;
      }
      dds_write(pose_w_.get(), &b);
    }
  }

  WorldReport Finish(WorldEnd end) {
    // No relay may run past here; Cyclone waits for one in progress.
    dds_set_listener(relay_r_.get(), nullptr);
    r_.relayed = relayed_.load();
    if (running_) {
      // Rule events already on their way belong to the run.
      TakeEvents();
      ApplyLateEvents();
      r_.wall_s = ToS(bus::MonotonicNs() - epoch_);
    }
    r_.end = end;
    r_.rejected = rejected_.counts();
    r_.sim_s = ToS(sim_);
    r_.final_yield = table_.assemblies().yield();
    r_.max_yield = table_.alive_count() / c_.target->size();
    r_.target_yield = TargetYield();
    r_.target_lowered = c_.target_yield == 0 && r_.target_yield < c_.modules / c_.target->size();
    r_.contacts = table_.contacts();
    r_.links = table_.links();
    r_.unlinks = table_.unlinks();
    r_.wrong_structures = table_.assemblies().wrong_structures();
    r_.sample_time_s.push_back(ToS(sim_));
    r_.sample_yield.push_back(r_.final_yield);
    // The end's account goes out before the clock that ends the robots, so
    // that an observer hears the run end before any robot leaves.
    PublishWorldStatus(2, static_cast<uint8_t>(end));
    PublishClock(2, static_cast<uint8_t>(end));
    // Let the stop reach every robot before the participant goes.
    dds_wait_for_acks(clock_w_.get(), DDS_SECS(2));
    dds_wait_for_acks(wstatus_w_.get(), DDS_SECS(1));
    // What robots reported before the stop reached them (a reset after the
    // last latch release, a half in flight) belongs to the run too.
    if (running_) {
      dds_sleepfor(DDS_MSECS(50));  // one more hop for what was sent as the stop went out
      TakeEvents();
      ApplyLateEvents();
    }
    r_.bonds_lost = recorder_.bonds_lost();
    r_.label_resets = recorder_.resets();
    r_.stale_firings = recorder_.stale_firings();
    r_.halves = recorder_.halves();
    r_.history = recorder_.TakeHistory();
    r_.history.end_time_s = ToS(sim_);
    // Robots on one host share one clock, so coordinator time orders the
    // applications as they happened.
    std::stable_sort(r_.history.applications.begin(), r_.history.applications.end(),
                     [](const Application& a, const Application& b) { return a.t_c < b.t_c; });
    return std::move(r_);
  }

  const WorldConfig c_;
  bus::Participant pp_;
  std::unique_ptr<Environment> env_;
  LatchTable table_;
  RunRecorder recorder_;
  const int hosts_;
  std::vector<Pose> poses_;
  bool lag_warned_ = false;
  bus::Entity clock_w_, info_w_, loss_w_, wstatus_w_, pose_w_, status_r_, control_r_, request_r_, event_r_, ws_;
  bus::Entity relay_r_, info_r_, roster_w_;
  std::atomic<uint64_t> relayed_{0};  // counted by the relay listener
  std::vector<bus::Entity> latch_w_, relay_w_;  // by host
  std::vector<char> seen_;
  int discovered_ = 0;
  uint64_t loss_seq_ = 0;
  bool running_ = false, stop_requested_ = false, paused_ = false, clock_changed_ = false;
  int64_t epoch_ = 0, sim_ = 0;
  double factor_ = c_.real_time_factor;  // the run's factor now (a monitor may change it)
  const int64_t pose_period_ns_ = static_cast<int64_t>(1e9 / std::clamp(c_.pose_rate_hz, 0.1, 1000.0));
  agent::ClockSegment clock_;            // simulated time as a function of wall time
  const std::pair<uint64_t, uint64_t> boot_ = bus::BootId();
  std::priority_queue<std::pair<int64_t, uint64_t>, std::vector<std::pair<int64_t, uint64_t>>, std::greater<>>
      deadlines_;
  WorldReport r_;
  // Who may say what: the swarm's limits, this participant, the participant
  // of each process (bound before the clock runs; read by the relay
  // listener once bound_), each reader's senders, the run controls' key.
  const agent::SampleLimits limits_;
  const dds_guid_t self_;
  std::vector<std::optional<dds_guid_t>> host_pp_;
  mutable std::mutex host_pp_mu_;  // the relay listener reads host_pp_; a restart writes it
  std::atomic<bool> bound_{false};
  bus::Senders status_s_, control_s_, request_s_, event_s_, relay_s_, info_s_;
  std::vector<agent::SeqWindow> event_seq_;  // by process
  std::optional<bus::ControlVerifier> control_;
  bus::Rejections rejected_{"the world"};
  bool foreign_warned_ = false;
  std::set<std::array<uint8_t, 16>> ready_observers_;  // participants of monitors that hear every process
  int64_t robots_seen_at_ = 0;                          // wall: every robot's status seen
  bool observers_warned_ = false;
  // Virtual time: the rounds (RunVirtual).
  struct VirtualTime {
    struct HostRound {
      uint64_t round = 0;  // its last report's
      int64_t next_ns = INT64_MAX, sent_ns = INT64_MAX;
      uint64_t requests = 0, events = 0;  // sent in all, as it counts them
      std::vector<uint64_t> links_to;     // link messages it sent to each process, in all
      // What the last grant it took part in said it must have received, and
      // whether it takes part in this one.
      uint64_t granted_links = UINT64_MAX, granted_latches = UINT64_MAX;
      bool involved = false;
    };
    uint64_t round = 0;
    std::vector<HostRound> hosts;
    std::vector<uint64_t> links_to, latches_to;     // what each process must have received
    uint64_t latches_written = 0;
    std::vector<uint64_t> requests_in, events_in;   // what each process's arrived
    std::vector<flotilla_dds_LatchRequest> requests;  // this round's, to apply at its end
    std::vector<flotilla_dds_RuleEvent> events;
  } vt_;
  bus::Entity grant_w_, report_r_;
  bus::Senders report_s_;
};

}  // namespace

StatusOr<std::unique_ptr<WorldHost>> WorldHost::Create(const WorldConfig& config, std::unique_ptr<Environment> env) {
  if (!config.rules || !config.target || config.modules < 2 || config.robots_per_host < 1 || !env ||
      !(config.real_time_factor > 0)) {
    return Status::InvalidArgument("a world needs a ruleset, a target, at least 2 robots and a positive time factor");
  }
  auto pp = bus::Participant::Create(config.domain,
                                     {config.liveliness_lease_s, {bus::Role::kWorld, config.run_id, -1}, config.security});
  if (!pp.ok()) return pp.status();
  auto host = std::make_unique<Host>(config, std::move(pp).value(), std::move(env));
  if (Status st = host->Init(); !st.ok()) return st;
  return std::unique_ptr<WorldHost>(std::move(host));
}

}  // namespace flotilla::world
