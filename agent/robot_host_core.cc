#include "agent/robot_host_core.h"

namespace flotilla::agent::host {

Status Host::Init() {
  const std::vector<std::string> mine = {bus::HostPartition(c_.host, c_.mailbox_group)};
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
                        Want{&relay_w_, bus::Topic::kLink, true, &world},
                        Want{&intervention_r_, bus::Topic::kIntervention, false, &none}}) {
    auto e = w.writer ? pp_.Writer(w.t, *w.parts) : pp_.Reader(w.t, *w.parts);
    if (!e.ok()) return e.status();
    *w.e = std::move(e).value();
  }
  clock_s_ = bus::Senders(clock_r_.get());
  latch_s_ = bus::Senders(latch_r_.get());
  link_s_ = bus::Senders(link_r_.get());
  roster_s_ = bus::Senders(roster_r_.get());
  intervention_s_ = bus::Senders(intervention_r_.get());
  ws_ = bus::Entity(dds_create_waitset(pp_.get()));
  const dds_entity_t rc = dds_create_readcondition(clock_r_.get(), DDS_ANY_STATE);
  if (rc < 0 || dds_waitset_attach(ws_.get(), rc, 0) != DDS_RETCODE_OK) {
    return Status::Unavailable("cannot wait on the bus");
  }
  // Real time: a live intervention wakes this thread (in virtual time a
  // round takes them, on its own waitset).
  if (!c_.virtual_time) {
    const dds_entity_t ic = dds_create_readcondition(intervention_r_.get(), DDS_ANY_STATE);
    if (ic < 0 || dds_waitset_attach(ws_.get(), ic, 0) != DDS_RETCODE_OK) {
      return Status::Unavailable("cannot wait on the bus");
    }
  }
  wake_ = bus::Entity(dds_create_guardcondition(pp_.get()));
  if (!wake_ || dds_waitset_attach(ws_.get(), wake_.get(), 0) != DDS_RETCODE_OK) {
    return Status::Unavailable("cannot wait on the bus");
  }
  if (c_.virtual_time) {
    auto g = pp_.Reader(bus::Topic::kTimeGrant, mine);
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
    for (const Wait& on : {Wait{&grant_r_, &ws_}, Wait{&link_r_, &round_ws_}, Wait{&latch_r_, &round_ws_},
                           Wait{&intervention_r_, &round_ws_}}) {
      const dds_entity_t cond = dds_create_readcondition(on.reader->get(), DDS_ANY_STATE);
      if (cond < 0 || dds_waitset_attach(on.waitset->get(), cond, 0) != DDS_RETCODE_OK) {
        return Status::Unavailable("cannot wait on the bus");
      }
    }
  }
  return Status::Ok();
}

// The main thread's loop, as its steps: wait for the bus (or the next
// delivery or timer), take the world's clock, watch that the world is
// there, take what the world and the peers sent (round by round in virtual
// time), and write what changed.
HostEnd Host::Run(const std::atomic<bool>& stop) {
  main_thread_ = std::this_thread::get_id();
  start_ns_ = WallNs();
  Prepare();
  HostEnd end = HostEnd::kInterrupted;
  while (!stop.load(std::memory_order_relaxed)) {
    Wait();
    HostLock lock(*this);
    if (TakeClock()) {
      end = HostEnd::kStopped;
      break;
    }
    if (WorldGone()) {
      end = HostEnd::kWorldGone;
      break;
    }
    TakeRoster();
    if (!c_.virtual_time) TakeInterventions();
    if (!c_.virtual_time && running_ && Now() >= kill_ns_) Die(Now());
    if (c_.virtual_time) {
      if (!TakeGrants()) {
        end = HostEnd::kWorldGone;
        break;
      }
    } else {
      TakeLatchStates();
      Pump();
    }
    WriteWhatChanged();
  }
  // No callback may run past here (it would outlive this host's state);
  // Cyclone waits for one in progress. Not under the lock it takes.
  dds_set_listener(link_r_.get(), nullptr);
  dds_set_listener(latch_r_.get(), nullptr);
  HostLock lock(*this);
  Finish();
  return end;
}

// Before the loop: a small swarm's writers to every process, and the
// listener that handles link messages and latch states where they arrive.
void Host::Prepare() {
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
}

// Until the bus has something, the next delivery or timer is due, or the
// idle wait ends.
void Host::Wait() {
  int64_t timeout;
  {
    HostLock lock(*this);
    timeout = announced_ ? kIdleWaitNs : kPollNs;
    if (running_ && !c_.virtual_time && std::min(NextDue(), kill_ns_) != INT64_MAX) {
      timeout = std::min(timeout, clock_.WallUntil(std::min(NextDue(), kill_ns_), WallNs()));
    }
  }
  if (timeout > 0) dds_waitset_wait(ws_.get(), nullptr, 0, timeout);
  dds_set_guardcondition(wake_.get(), false);
}

// The world's clock samples: simulated time as the world runs it (exact on
// its host); true once it says the run stopped.
bool Host::TakeClock() {
  bool stopped = false;
  bus::TakeAll<flotilla_dds_Clock>(clock_r_.get(), [&](const flotilla_dds_Clock& s, const dds_sample_info_t& info) {
    if (!info.valid_data || !ClockHolds(s, info)) return;
    // Running (1) or paused (3): the clock runs at the factor, or stands.
    const bool on = s.state == 1 || s.state == 3;
    const double rate = s.state == 1 ? s.real_time_factor : 0;
    if (on && s.boot_id_hi == boot_.first && s.boot_id_lo == boot_.second && boot_.first != 0) {
      clock_.SetExact({s.anchor_wall_ns, s.anchor_sim_ns, rate});
    } else {
      // Waiting or stopped, the clock stands: one that ran from a waiting
      // sample would be ahead by the wait times the factor once the world
      // starts (a clock never runs backward), and every status stamped so.
      clock_.Update(s.sim_time_ns, on ? rate : 0, WallNs());
    }
    if (on && !running_) {
      running_ = true;
      // Started again: the kills to come are its own, not the one before.
      if (c_.restarted) {
        started_ns_ = clock_.Now(WallNs());
        kill_ns_ = KillNs(ToS(started_ns_));
      }
      stats_.discovered_after_s = ToS(WallNs() - start_ns_);
      spdlog::info("clock running after {:.2f} s", stats_.discovered_after_s);
    }
    if (s.state == 2) stopped = true;
  });
  return stopped;
}

// Whether the world's clock writer is alive (its liveliness lease, its
// participant matched): back once the world takes what this process writes
// again; gone when it stays away past the grace.
bool Host::WorldGone() {
  dds_subscription_matched_status_t ms{};
  dds_get_subscription_matched_status(clock_r_.get(), &ms);
  dds_liveliness_changed_status_t live{};
  dds_get_liveliness_changed_status(clock_r_.get(), &live);
  if (ms.current_count > 0 && live.alive_count > 0) {
    world_seen_ = true;
    // (A reliable writer keeps what it wrote until the world's reader
    // acknowledges it.)
    if (world_lost_at_ != 0 && bus::MatchedReaders(event_w_.get()) > 0 &&
        bus::MatchedReaders(request_w_.get()) > 0) {
      WorldBack();
    }
    return false;
  }
  if (!world_seen_) return false;
  // Lost for a moment (this process was stopped or starved past the
  // world's lease) or for good: a grace period tells them apart.
  const int64_t wall = WallNs();
  if (world_lost_at_ == 0) world_lost_at_ = wall;
  if (wall - world_lost_at_ <= kWorldGraceNs) return false;
  spdlog::warn("the world's clock is gone");
  return true;
}

// The writers the listener wanted (opened here, with their probe), and the
// robots' status: written when changed, and every second whatever.
void Host::WriteWhatChanged() {
  for (int host : wanted_writers_) LinkWriter(host);
  wanted_writers_.clear();
  if (const int64_t wall = WallNs(); wall - last_refresh_ >= kStatusRefreshNs) {
    for (Robot& r : robots_) r.dirty = true;
    last_refresh_ = wall;
  }
  if (!announced_) announced_ = MayAnnounce(start_ns_);
  for (int i = 0; i < count_ && announced_; ++i) {
    if (robots_[i].dirty) PublishStatus(i);
  }
}

void Host::Finish() {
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

}  // namespace flotilla::agent::host

namespace flotilla::agent {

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
  auto host = std::make_unique<host::Host>(config, std::move(pp).value());
  if (Status st = host->Init(); !st.ok()) return st;
  return std::unique_ptr<RobotHost>(std::move(host));
}

}  // namespace flotilla::agent
