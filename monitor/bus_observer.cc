#include "monitor/bus_observer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>

#include "agent/sample_checks.h"
#include "idl/bus.h"
#include "idl/mirror.h"
#include "idl/control_auth.h"
#include "idl/host_clock.h"

namespace flotilla::monitor {

namespace {

constexpr uint32_t kMaxId = 1u << 24;  // robot ids a run can have (deploy/io/run_plan.h)
constexpr uint32_t kMaxInterventionBytes = 1u << 20;  // a delay's samples, at most about 100,000

class Observer final : public BusObserver {
 public:
  Observer(bus::Participant pp, BusObserverOptions o) : pp_(std::move(pp)), o_(o) {}

  Status Init() {
    const std::vector<std::string> none, world = {bus::kWorldPartition}, hosts = {"h*"};
    struct Want {
      bus::Entity* e;
      bus::Topic t;
      const std::vector<std::string>* parts;
      bool on;
    };
    for (const Want& w : {Want{&status_r_, bus::Topic::kRobotStatus, &none, true},
                          Want{&event_r_, bus::Topic::kRuleEvent, &world, true},
                          Want{&pose_r_, bus::Topic::kPose, &none, true},
                          Want{&wstatus_r_, bus::Topic::kWorldStatus, &none, true},
                          Want{&clock_r_, bus::Topic::kClock, &none, true},
                          Want{&info_r_, bus::Topic::kRunInfo, &none, true},
                          Want{&intervention_r_, bus::Topic::kIntervention, &none, true},
                          Want{&latch_r_, bus::Topic::kLatchState, &hosts, o_.latches},
                          Want{&link_r_, bus::Topic::kLink, &hosts, o_.links}}) {
      if (!w.on) continue;
      auto e = w.t == bus::Topic::kRuleEvent && o_.complete_events ? pp_.RecorderReader(w.t, *w.parts)
                                                                   : pp_.ObserverReader(w.t, *w.parts);
      if (!e.ok()) return e.status();
      *w.e = std::move(e).value();
    }
    auto c = pp_.Writer(bus::Topic::kRunControl, {});
    if (!c.ok()) return c.status();
    control_w_ = std::move(c).value();
    auto ro = pp_.ObserverReader(bus::Topic::kRoster, none);
    if (!ro.ok()) return ro.status();
    roster_r_ = std::move(ro).value();
    for (auto [r, s] : {std::pair{&status_r_, &status_s_}, {&event_r_, &event_s_}, {&pose_r_, &pose_s_},
                        {&wstatus_r_, &wstatus_s_}, {&clock_r_, &clock_s_}, {&latch_r_, &latch_s_},
                        {&link_r_, &link_s_}, {&roster_r_, &roster_s_}, {&info_r_, &info_s_},
                        {&intervention_r_, &intervention_s_}}) {
      if (*r) *s = bus::Senders(r->get());
    }
    ws_ = bus::Entity(dds_create_waitset(pp_.get()));
    for (const bus::Entity* r :
         {&status_r_, &event_r_, &pose_r_, &wstatus_r_, &clock_r_, &info_r_, &intervention_r_, &latch_r_, &link_r_}) {
      if (!*r) continue;
      const dds_entity_t rc = dds_create_readcondition(r->get(), DDS_ANY_STATE);
      if (rc < 0 || dds_waitset_attach(ws_.get(), rc, 0) != DDS_RETCODE_OK) {
        return Status::Unavailable("cannot wait on the bus");
      }
    }
    return Status::Ok();
  }

  void Poll(int64_t timeout_ns, BusBatch& out) override {
    if (timeout_ns > 0) dds_waitset_wait(ws_.get(), nullptr, 0, timeout_ns);
    out.wall_ns = bus::MonotonicNs();
    out.unix_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::system_clock::now().time_since_epoch()).count();
    TakeRoster(out);
    TakeInfo(out);
    TakeInterventions(out);
    TakeWorld(out);
    TakeStatus(out);
    TakeEvents(out);
    TakePoses(out);
    if (latch_r_) TakeLatches(out);
    if (link_r_) TakeLinks(out);
    AnnounceReady();
  }

  // The world starts the clock once this monitor hears every writer a
  // recording needs from the start (readers match writers on their own
  // side too: best effort data from a writer not yet known is lost).
  void AnnounceReady() {
    if (ready_sent_ || o_.announce_ready_hosts <= 0 || !o_.control_key) return;
    dds_subscription_matched_status_t st{}, ev{};
    dds_get_subscription_matched_status(status_r_.get(), &st);
    dds_get_subscription_matched_status(event_r_.get(), &ev);
    const uint32_t hosts = static_cast<uint32_t>(o_.announce_ready_hosts);
    if (st.current_count < hosts || ev.current_count < hosts + 1) return;  // + the world's bond losses
    if (Status s = Send(o_.run_id, bus::kObserverReady, 0, {}); !s.ok()) {
      spdlog::warn("{}", s.message());
      return;
    }
    ready_sent_ = true;
  }

  Status Send(uint32_t run_id, uint8_t command, double real_time_factor, const std::string& intervention) override {
    if (!o_.control_key) {
      return Status::FailedPrecondition(
          "this monitor cannot control the run: it has no control key (give it the run folder, or --control-key)");
    }
    flotilla_dds_RunControl c{};
    c.run_id = run_id;
    c.command = command;
    c.reason = 3;  // stopped by request
    c.real_time_factor = real_time_factor;
    c.intervention._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(intervention.data()));
    c.intervention._length = c.intervention._maximum = static_cast<uint32_t>(intervention.size());
    c.intervention._release = false;
    bus::SignControl(*o_.control_key, pp_.guid(), c);
    const dds_return_t rc = dds_write(control_w_.get(), &c);
    if (rc != DDS_RETCODE_OK) return Status::Unavailable(std::string("cannot send a run control: ") + dds_strretcode(rc));
    return Status::Ok();
  }

  int writers_matched() const override {
    dds_subscription_matched_status_t m{};
    dds_get_subscription_matched_status(status_r_.get(), &m);
    return static_cast<int>(m.current_count);
  }

 private:
  // Who the monitor believes. A world: the first participant that names
  // itself the world of a run (of this monitor's run, if it knows it). A
  // robot's samples: from the participant the world's roster names for its
  // process, or, until the roster is heard, one that claims that process.
  // A replay published on the domain (flotilla replay --publish) speaks for
  // both, to a monitor that does not know its run beforehand.
  bool FromWorld(bus::Senders& senders, const dds_sample_info_t& info) {
    const bus::Sender* from = senders.Of(info.publication_handle);
    if (!from) return false;
    const bus::Identity& id = from->id;
    if (id.role == bus::Role::kReplay) return o_.run_id == 0;
    if (id.role != bus::Role::kWorld || (o_.run_id != 0 && id.run_id != o_.run_id)) return false;
    auto [it, fresh] = worlds_.try_emplace(id.run_id, from->participant);
    return bus::SameParticipant(it->second, from->participant);
  }
  bool FromRobotsHost(bus::Senders& senders, const dds_sample_info_t& info, uint32_t robot) {
    const bus::Sender* from = senders.Of(info.publication_handle);
    if (!from) return false;
    const bus::Identity& id = from->id;
    if (id.role == bus::Role::kReplay) return o_.run_id == 0;
    if (id.role != bus::Role::kAgent || (o_.run_id != 0 && id.run_id != o_.run_id) || id.host < 0) return false;
    auto it = roster_.find({id.run_id, id.host});
    if (it != roster_.end()) return bus::SameParticipant(it->second, from->participant);
    // Before the roster: the claim, checked against the run's layout if known.
    const uint32_t per = static_cast<uint32_t>(std::max(1, o_.robots_per_process));
    return o_.robots_per_process <= 0 || robot / per == static_cast<uint32_t>(id.host);
  }

  void TakeRoster(BusBatch& out) {
    bus::TakeLoaned<flotilla_dds_Roster>(roster_r_.get(), [&](const flotilla_dds_Roster& s,
                                                              const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      const bus::Sender* from = roster_s_.Of(info.publication_handle);
      if (!FromWorld(roster_s_, info) || !from || from->id.run_id != s.run_id || agent::RosterProblem(0, s)) {
        ++out.rejected;
        return;
      }
      for (uint32_t k = 0; k < s.participants._length / 16; ++k) {
        dds_guid_t g{};
        std::memcpy(g.v, s.participants._buffer + 16 * k, sizeof g.v);
        roster_[{s.run_id, static_cast<int>(s.first_host + k)}] = g;
      }
    });
  }

  void TakeWorld(BusBatch& out) {
    bus::TakeAll<flotilla_dds_WorldStatus>(wstatus_r_.get(), [&](const flotilla_dds_WorldStatus& s,
                                                                 const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (!FromWorld(wstatus_s_, info)) {
        ++out.rejected;
        return;
      }
      pb::WorldStatus& w = out.worlds.emplace_back();
      bus::ToProto(s, &w);
      // What a reader believes of the counts: bounded, a factor finite.
      w.set_real_time_factor(std::isfinite(s.real_time_factor) ? s.real_time_factor : 0);
      w.set_robots_expected(std::min(s.robots_expected, kMaxId));
      w.set_robots_discovered(std::min(s.robots_discovered, kMaxId));
      w.set_robots_alive(std::min(s.robots_alive, kMaxId));
      w.set_yield(std::min(s.yield, kMaxId));
      w.set_max_yield(std::min(s.max_yield, kMaxId));
    });
    bus::TakeAll<flotilla_dds_Clock>(clock_r_.get(), [&](const flotilla_dds_Clock& s, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (!FromWorld(clock_s_, info)) {
        ++out.rejected;
        return;
      }
      pb::Clock& c = out.clocks.emplace_back();
      bus::ToProto(s, &c);
      c.set_real_time_factor(std::isfinite(s.real_time_factor) ? s.real_time_factor : 0);
    });
  }

  void TakeStatus(BusBatch& out) {
    bus::TakeAll<flotilla_dds_RobotStatus>(status_r_.get(), [&](const flotilla_dds_RobotStatus& s,
                                                                const dds_sample_info_t& info) {
      if (s.robot_id >= kMaxId) {
        ++out.rejected;
        return;
      }
      if (!info.valid_data) {
        // The robot's process is gone (liveliness lost) or it left; a
        // dispose names its writer, which must be the robot's own.
        if (info.instance_state == DDS_IST_ALIVE) return;
        if (info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED && status_s_.Of(info.publication_handle) &&
            !FromRobotsHost(status_s_, info, s.robot_id)) {
          ++out.rejected;
          return;
        }
        Lost(out, s.robot_id);
        return;
      }
      if (!FromRobotsHost(status_s_, info, s.robot_id)) {
        ++out.rejected;
        return;
      }
      pb::RobotStatus& r = out.statuses.emplace_back();
      bus::ToProto(s, &r);
      // A peer beyond any swarm is no peer.
      const int before = r.peer_size();
      auto* peers = r.mutable_peer();
      peers->erase(std::remove_if(peers->begin(), peers->end(), [](const pb::Peer& p) { return p.robot() >= kMaxId; }),
                   peers->end());
      out.rejected += static_cast<uint64_t>(before - r.peer_size());
      // Cyclone tells an end that comes while the newest sample is unread
      // on that sample (as the world reads it, world_discovery.cc): lost
      // once the robot's writer is gone.
      if (info.instance_state == DDS_IST_NOT_ALIVE_NO_WRITERS ||
          (info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED &&
           !bus::StillMatched(status_r_.get(), info.publication_handle))) {
        Lost(out, s.robot_id);
      }
    });
  }

  static void Lost(BusBatch& out, uint32_t robot) {
    pb::RobotStatus& r = out.statuses.emplace_back();
    r.set_robot_id(robot);
    r.set_lost(true);
  }

  void TakeEvents(BusBatch& out) {
    bus::TakeAll<flotilla_dds_RuleEvent>(event_r_.get(), [&](const flotilla_dds_RuleEvent& e,
                                                             const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      const bool worlds = e.kind >= bus::kBondLostEvent;  // kinds 4..6 the world writes
      if (e.robot >= kMaxId || e.kind > bus::kRestartedEvent ||
          !(worlds ? FromWorld(event_s_, info) : FromRobotsHost(event_s_, info, e.robot))) {
        ++out.rejected;
        return;
      }
      bus::ToProto(e, &out.events.emplace_back());
    });
  }

  void TakePoses(BusBatch& out) {
    bus::TakeAll<flotilla_dds_PoseBlock>(pose_r_.get(), [&](const flotilla_dds_PoseBlock& b,
                                                            const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (b.first_robot >= kMaxId || b.count > bus::kPoseBlock || !FromWorld(pose_s_, info)) {
        ++out.rejected;
        return;
      }
      for (int k = 0; k < b.count; ++k) {
        // A body the world could not place (NaN) is not drawn.
        if (!std::isfinite(b.x_m[k]) || !std::isfinite(b.y_m[k]) || !std::isfinite(b.yaw_rad[k])) {
          ++out.rejected;
          return;
        }
      }
      bus::ToProto(b, &out.poses.emplace_back());
    });
  }

  void TakeLatches(BusBatch& out) {
    bus::TakeAll<flotilla_dds_LatchState>(latch_r_.get(), [&](const flotilla_dds_LatchState& s,
                                                              const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (s.robot >= kMaxId || s.peer >= kMaxId || !FromWorld(latch_s_, info)) {
        ++out.rejected;
        return;
      }
      bus::ToProto(s, &out.latches.emplace_back());
    });
  }

  void TakeLinks(BusBatch& out) {
    bus::TakeAll<flotilla_dds_LinkMessage>(link_r_.get(), [&](const flotilla_dds_LinkMessage& m,
                                                              const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (m.src >= kMaxId || !(FromWorld(link_s_, info) || FromRobotsHost(link_s_, info, m.src))) {
        ++out.rejected;
        return;
      }
      bus::ToProto(m, &out.links.emplace_back());
    });
  }

  // RunInfo holds a sequence: taken on loan, copied out, returned.
  void TakeInfo(BusBatch& out) {
    void* samples[4] = {nullptr, nullptr, nullptr, nullptr};
    dds_sample_info_t info[4];
    const dds_return_t n = dds_take(info_r_.get(), samples, info, 4, 4);
    for (int i = 0; i < n; ++i) {
      if (!info[i].valid_data) continue;
      const auto* s = static_cast<const flotilla_dds_RunInfo*>(samples[i]);
      const bus::Sender* from = info_s_.Of(info[i].publication_handle);
      if (!FromWorld(info_s_, info[i]) || !from || (from->id.role == bus::Role::kWorld && from->id.run_id != s->run_id)) {
        ++out.rejected;
        continue;
      }
      RunInfoObs r;
      r.run_id = s->run_id;
      if (s->plan._buffer) r.plan.assign(reinterpret_cast<const char*>(s->plan._buffer), s->plan._length);
      out.info = std::move(r);
    }
    if (n > 0) dds_return_loan(info_r_.get(), samples, n);
  }

  // The world's interventions: its own, an Intervention of a size a run
  // writes that parses and does something.
  void TakeInterventions(BusBatch& out) {
    bus::TakeLoaned<flotilla_dds_InterventionEvent>(
        intervention_r_.get(), [&](const flotilla_dds_InterventionEvent& e, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          pb::AppliedIntervention a;
          if (!FromWorld(intervention_s_, info) || e.intervention._length > kMaxInterventionBytes ||
              !a.ParseFromArray(e.intervention._buffer, static_cast<int>(e.intervention._length)) ||
              a.index() != e.index || a.description().size() > 4096 ||
              a.intervention().action_case() == pb::Intervention::ACTION_NOT_SET) {
            ++out.rejected;
            return;
          }
          a.set_t(static_cast<double>(e.sim_time_ns) * 1e-9);
          a.set_index(e.index);
          out.interventions.push_back(std::move(a));
        });
  }

  bus::Participant pp_;
  BusObserverOptions o_;
  bool ready_sent_ = false;
  bus::Entity roster_r_;
  bus::Senders status_s_, event_s_, pose_s_, wstatus_s_, clock_s_, latch_s_, link_s_, roster_s_, info_s_,
      intervention_s_;
  std::map<uint32_t, dds_guid_t> worlds_;               // by run id
  std::map<std::pair<uint32_t, int>, dds_guid_t> roster_;  // (run id, process) -> participant
  bus::Entity status_r_, event_r_, pose_r_, wstatus_r_, clock_r_, info_r_, intervention_r_, latch_r_, link_r_,
      control_w_, ws_;
};

}  // namespace

StatusOr<std::unique_ptr<BusObserver>> BusObserver::Create(uint32_t domain, BusObserverOptions options) {
  auto pp = bus::Participant::Create(domain, {1.0, {bus::Role::kMonitor, options.run_id, -1}, options.security});
  if (!pp.ok()) return pp.status();
  auto o = std::make_unique<Observer>(std::move(pp).value(), options);
  if (Status st = o->Init(); !st.ok()) return st;
  return std::unique_ptr<BusObserver>(std::move(o));
}

}  // namespace flotilla::monitor
