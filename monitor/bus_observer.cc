#include "monitor/bus_observer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "idl/bus.h"
#include "idl/host_clock.h"

namespace flotilla::monitor {

void BusBatch::Clear() {
  statuses.clear();
  lost.clear();
  events.clear();
  poses.clear();
  world.reset();
  info.reset();
  rejected = 0;
}

namespace {

double ToS(int64_t ns) { return static_cast<double>(ns) * 1e-9; }

class Observer final : public BusObserver {
 public:
  explicit Observer(bus::Participant pp) : pp_(std::move(pp)) {}

  Status Init() {
    const std::vector<std::string> none, world = {bus::kWorldPartition};
    struct Want {
      bus::Entity* e;
      bus::Topic t;
      const std::vector<std::string>* parts;
    };
    for (const Want& w : {Want{&status_r_, bus::Topic::kRobotStatus, &none},
                          Want{&event_r_, bus::Topic::kRuleEvent, &world},
                          Want{&pose_r_, bus::Topic::kPose, &none},
                          Want{&wstatus_r_, bus::Topic::kWorldStatus, &none},
                          Want{&info_r_, bus::Topic::kRunInfo, &none}}) {
      auto e = pp_.ObserverReader(w.t, *w.parts);
      if (!e.ok()) return e.status();
      *w.e = std::move(e).value();
    }
    auto c = pp_.Writer(bus::Topic::kRunControl, {});
    if (!c.ok()) return c.status();
    control_w_ = std::move(c).value();
    ws_ = bus::Entity(dds_create_waitset(pp_.get()));
    for (const bus::Entity* r : {&status_r_, &event_r_, &pose_r_, &wstatus_r_, &info_r_}) {
      const dds_entity_t rc = dds_create_readcondition(r->get(), DDS_ANY_STATE);
      if (rc < 0 || dds_waitset_attach(ws_.get(), rc, 0) != DDS_RETCODE_OK) {
        return Status::Unavailable("cannot wait on the bus");
      }
    }
    return Status::Ok();
  }

  void Poll(int64_t timeout_ns, BusBatch& out) override {
    if (timeout_ns > 0) dds_waitset_wait(ws_.get(), nullptr, 0, timeout_ns);
    const double wall = ToS(bus::MonotonicNs());
    TakeInfo(out);
    bus::TakeAll<flotilla_dds_WorldStatus>(wstatus_r_.get(), [&](const flotilla_dds_WorldStatus& s,
                                                                 const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      WorldObs w;
      w.run_id = s.run_id;
      w.state = s.state;
      w.reason = s.reason;
      w.t = ToS(s.sim_time_ns);
      w.real_time_factor = std::isfinite(s.real_time_factor) ? s.real_time_factor : 0;
      w.expected = static_cast<int>(std::min<uint32_t>(s.robots_expected, 1u << 24));
      w.discovered = static_cast<int>(std::min<uint32_t>(s.robots_discovered, 1u << 24));
      w.alive = static_cast<int>(std::min<uint32_t>(s.robots_alive, 1u << 24));
      w.yield = static_cast<int>(std::min<uint32_t>(s.yield, 1u << 24));
      w.max_yield = static_cast<int>(std::min<uint32_t>(s.max_yield, 1u << 24));
      w.encounters = s.encounters;
      w.contacts = s.contacts;
      w.links = s.links;
      w.unlinks = s.unlinks;
      w.wrong_structures = s.wrong_structures;
      w.bonds_lost = s.bonds_lost;
      w.timeout_releases = s.timeout_releases;
      w.stale_firings = s.stale_firings;
      w.label_resets = s.label_resets;
      w.halves = s.halves;
      out.world = w;
    });
    bus::TakeAll<flotilla_dds_RobotStatus>(status_r_.get(), [&](const flotilla_dds_RobotStatus& s,
                                                                const dds_sample_info_t& info) {
      if (!info.valid_data) {
        // The robot's process is gone (liveliness lost) or it left.
        if (info.instance_state != DDS_IST_ALIVE) out.lost.push_back(static_cast<int>(s.robot_id));
        return;
      }
      if (s.robot_id >= (1u << 24)) {
        ++out.rejected;
        return;
      }
      RobotObs r;
      r.robot = static_cast<int>(s.robot_id);
      r.label = {s.label_a, s.label_n};
      r.latched = s.latched_mask;
      r.bonded = s.bonded_mask;
      for (int k = 0; k < kMaxSlots; ++k) {
        r.peer[k] = s.peer[k] == bus::kNoRobot || s.peer[k] >= (1u << 24) ? -1 : static_cast<int>(s.peer[k]);
        r.peer_slot[k] = s.peer_slot[k];
      }
      r.busy = s.busy;
      r.committed = s.committed;
      r.aborted = s.aborted;
      r.t = ToS(s.sim_time_ns);
      r.seq = s.seq;
      r.bus_hop_us = s.bus_hop_us;
      out.statuses.push_back(r);
    });
    bus::TakeAll<flotilla_dds_RuleEvent>(event_r_.get(), [&](const flotilla_dds_RuleEvent& e,
                                                             const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (e.robot >= (1u << 24) || e.kind > 3) {
        ++out.rejected;
        return;
      }
      RuleObs r;
      r.robot = static_cast<int>(e.robot);
      r.txn = e.txn;
      r.kind = e.kind;
      r.rule = e.rule;
      r.coordinator = e.coordinator;
      r.slot = e.slot;
      r.peer = e.peer >= (1u << 24) ? -1 : static_cast<int>(e.peer);
      r.before = {e.before_a, e.before_n};
      r.after = {e.after_a, e.after_n};
      r.t = ToS(e.sim_time_ns);
      r.wall_s = wall;
      out.events.push_back(r);
    });
    bus::TakeAll<flotilla_dds_PoseBlock>(pose_r_.get(), [&](const flotilla_dds_PoseBlock& b,
                                                            const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      const int n = std::min<int>(b.count, bus::kPoseBlock);
      if (b.first_robot >= (1u << 24)) {
        ++out.rejected;
        return;
      }
      PoseObs p;
      p.first = static_cast<int>(b.first_robot);
      p.t = ToS(b.sim_time_ns);
      p.world_wall_ns = b.wall_ns;
      for (int k = 0; k < n; ++k) {
        // A body the world could not place (NaN) is not drawn.
        if (!std::isfinite(b.x_m[k]) || !std::isfinite(b.y_m[k]) || !std::isfinite(b.yaw_rad[k])) {
          ++out.rejected;
          break;
        }
        p.x.push_back(b.x_m[k]);
        p.y.push_back(b.y_m[k]);
        p.yaw.push_back(b.yaw_rad[k]);
      }
      out.poses.push_back(std::move(p));
    });
  }

  Status Send(uint32_t run_id, uint8_t command, double real_time_factor) override {
    flotilla_dds_RunControl c{};
    c.run_id = run_id;
    c.command = command;
    c.reason = 3;  // stopped by request
    c.real_time_factor = real_time_factor;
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
  // RunInfo holds a sequence: taken on loan, copied out, returned.
  void TakeInfo(BusBatch& out) {
    void* samples[4] = {nullptr, nullptr, nullptr, nullptr};
    dds_sample_info_t info[4];
    const dds_return_t n = dds_take(info_r_.get(), samples, info, 4, 4);
    for (int i = 0; i < n; ++i) {
      if (!info[i].valid_data) continue;
      const auto* s = static_cast<const flotilla_dds_RunInfo*>(samples[i]);
      RunInfoObs r;
      r.run_id = s->run_id;
      if (s->plan._buffer) r.plan.assign(reinterpret_cast<const char*>(s->plan._buffer), s->plan._length);
      out.info = std::move(r);
    }
    if (n > 0) dds_return_loan(info_r_.get(), samples, n);
  }

  bus::Participant pp_;
  bus::Entity status_r_, event_r_, pose_r_, wstatus_r_, info_r_, control_w_, ws_;
};

}  // namespace

StatusOr<std::unique_ptr<BusObserver>> BusObserver::Create(uint32_t domain) {
  auto pp = bus::Participant::Create(domain);
  if (!pp.ok()) return pp.status();
  auto o = std::make_unique<Observer>(std::move(pp).value());
  if (Status st = o->Init(); !st.ok()) return st;
  return std::unique_ptr<BusObserver>(std::move(o));
}

}  // namespace flotilla::monitor
