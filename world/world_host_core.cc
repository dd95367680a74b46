#include "world/world_host_core.h"

namespace flotilla::world::host {

Status Host::Init() {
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
                        Want{&intervention_w_, bus::Topic::kIntervention, true, &none},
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
  for (int m = 0; m < bus::Mailboxes(hosts_, c_.mailbox_group); ++m) {
    const std::string part = bus::HostPartition(m * c_.mailbox_group, c_.mailbox_group);
    auto w = pp_.Writer(bus::Topic::kLatchState, {part});
    if (!w.ok()) return w.status();
    latch_w_.push_back(std::move(w).value());
    auto l = pp_.Writer(bus::Topic::kLink, {part});
    if (!l.ok()) return l.status();
    relay_w_.push_back(std::move(l).value());
  }
  if (c_.virtual_time) {
    // A grant goes to the partitions of the processes it concerns: the
    // others do not wake for it.
    for (int m = 0; m < bus::Mailboxes(hosts_, c_.mailbox_group); ++m) {
      auto g = pp_.Writer(bus::Topic::kTimeGrant, {bus::HostPartition(m * c_.mailbox_group, c_.mailbox_group)});
      if (!g.ok()) return g.status();
      grant_w_.push_back(std::move(g).value());
    }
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

// The run as its phases: discovery, the binding of every process, then
// the clock (real time) or the rounds (virtual time) until the run ends.
WorldReport Host::Run(const std::atomic<bool>& stop) {
  if (std::optional<WorldEnd> end = Discover(stop)) return Finish(*end);
  // Running. Every process is bound to its participant now; the relay
  // listener reads those bindings from here on.
  bound_.store(true, std::memory_order_release);
  PublishRoster();
  epoch_ = bus::MonotonicNs();
  clock_ = {epoch_, 0, c_.real_time_factor};
  running_ = true;
  if (c_.virtual_time) return RunVirtual(stop);
  return Finish(RunClock(stop));
}

// Until every robot's status is seen and every endpoint matched both
// ways; the end of a run that never started, if it did not.
std::optional<WorldEnd> Host::Discover(const std::atomic<bool>& stop) {
  const int64_t start = bus::MonotonicNs();
  int64_t last_clock = 0, last_status = 0, last_progress = start;
  for (;;) {
    if (stop.load() || stop_requested_) return WorldEnd::kStopped;
    dds_waitset_wait(ws_.get(), nullptr, 0, kMaxWaitNs);
    TakeStatus();
    TakeControl();
    TakeRunInfo();
    if (!r_.conflict.empty()) {
      spdlog::error("{}", r_.conflict);
      return WorldEnd::kConflict;
    }
    const int64_t wall = bus::MonotonicNs();
    if (Discovered()) break;
    if (wall - last_progress > 5'000'000'000) {
      spdlog::info("discovery after {:.0f} s: {}", ToS(wall - start), DiscoveryProgress());
      last_progress = wall;
    }
    if (wall - last_clock > kClockRefreshNs) {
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
      return WorldEnd::kNotDiscovered;
    }
  }
  r_.discovery_wall_s = ToS(bus::MonotonicNs() - start);
  spdlog::info("{} robots discovered in {:.2f} s; clock starts at {}x", c_.modules, r_.discovery_wall_s,
               c_.real_time_factor);
  return std::nullopt;
}

// Real time: the environment's events up to the clock, the robots' words,
// the stop conditions, the clock and the status told; until the run ends.
WorldEnd Host::RunClock(const std::atomic<bool>& stop) {
  double next_sample = 0;
  int64_t last_clock = 0, last_status = 0, last_pose = 0;
  std::vector<Touch> touches;
  for (;;) {
    const int64_t wall = bus::MonotonicNs();
    const bool behind = CatchUp(wall, touches);
    TakeRequests();
    TakeEvents();
    TakeStatus();
    TakeControl();
    TakeRunInfo();
    Track();
    Sample(next_sample);
    const int target = TargetYield();
    if (target > 0 && table_.assemblies().yield() >= target) return WorldEnd::kTargetYield;
    if (c_.time_limit_s > 0 && ToS(sim_) >= c_.time_limit_s) return WorldEnd::kTimeLimit;
    if (stop.load() || stop_requested_) return WorldEnd::kStopped;
    const uint8_t state = paused_ ? bus::kPaused : bus::kRunning;
    // A new segment of the clock is announced at once, but only once the
    // environment stands at its start, so that a paused status tells the
    // time the run stands still at.
    const bool announce = clock_changed_ && (sim_ >= clock_.anchor_sim_ns || behind);
    if (wall - last_clock >= kClockRefreshNs || announce) {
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
    SleepUntilDue();
  }
}

// The environment's events and the latch deadlines due, in time order; for
// at most kMaxCatchUpNs of wall time, so that the bus is served even when
// the environment is slower than the clock. Whether it fell behind.
bool Host::CatchUp(int64_t wall, std::vector<Touch>& touches) {
  const int64_t now = Now(wall);
  bool behind = false;
  for (int n = 1;; ++n) {
    if ((n & 63) == 0 && bus::MonotonicNs() - wall > kMaxCatchUpNs) {
      behind = true;
      break;
    }
    if (NextWorldEvent() > now) break;
    StepWorldEvent(touches);
  }
  // An environment slower than the clock (a large tank at a high factor)
  // falls behind it: say so once, with the cure.
  if (behind && !lag_warned_ && sim_ < now - ToNs(1.0)) {
    spdlog::warn("the environment runs {:.1f} s (simulated) behind the clock: lower the real-time factor",
                 ToS(now - sim_));
    lag_warned_ = true;
  }
  if (!behind) sim_ = now;
  return behind;
}

// Until the next event is due, or the bus has something.
void Host::SleepUntilDue() {
  const int64_t next = NextWorldEvent();
  int64_t wait = kMaxWaitNs;
  if (next != INT64_MAX && clock_.rate > 0) {
    wait = std::min<int64_t>(wait, static_cast<int64_t>(static_cast<double>(next - Now(bus::MonotonicNs())) /
                                                        clock_.rate));
  }
  if (wait > 0) dds_waitset_wait(ws_.get(), nullptr, 0, wait);
}

void Host::Sample(double& next_sample) {
  const double every = c_.sample_every_s > 0 ? c_.sample_every_s : (c_.time_limit_s > 0 ? c_.time_limit_s / 200 : 10);
  while (ToS(sim_) >= next_sample) {
    r_.sample_time_s.push_back(next_sample);
    r_.sample_yield.push_back(table_.assemblies().yield());
    next_sample += every;
  }
}

void Host::Serve(int64_t& last_clock, int64_t& last_status, int64_t& last_pose) {
  const int64_t wall = bus::MonotonicNs();
  if (wall - last_clock >= kClockRefreshNs) {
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

int Host::TargetYield() const {
  // Robots given up come back when their processes are started again
  // (swarm.restart "fresh"): the target stays what the whole swarm allows.
  const int most = (c_.restart ? c_.modules : table_.alive_count()) / c_.target->size();
  return c_.target_yield > 0 ? c_.target_yield : most;
}

void Host::Track() {
  const int y = table_.assemblies().yield();
  if (y > 0 && r_.first_target_time_s < 0) r_.first_target_time_s = ToS(sim_);
  const int most = table_.alive_count() / c_.target->size();
  if (most > 0 && y >= most && r_.max_yield_time_s < 0) r_.max_yield_time_s = ToS(sim_);
}

}  // namespace flotilla::world::host

namespace flotilla::world {

StatusOr<std::unique_ptr<WorldHost>> WorldHost::Create(const WorldConfig& config, std::unique_ptr<Environment> env) {
  if (!config.rules || !config.target || config.modules < 2 || config.robots_per_host < 1 || !env ||
      !(config.real_time_factor > 0)) {
    return Status::InvalidArgument("a world needs a ruleset, a target, at least 2 robots and a positive time factor");
  }
  auto pp = bus::Participant::Create(config.domain,
                                     {config.liveliness_lease_s, {bus::Role::kWorld, config.run_id, -1}, config.security});
  if (!pp.ok()) return pp.status();
  auto host = std::make_unique<host::Host>(config, std::move(pp).value(), std::move(env));
  if (Status st = host->Init(); !st.ok()) return st;
  return std::unique_ptr<WorldHost>(std::move(host));
}

}  // namespace flotilla::world
