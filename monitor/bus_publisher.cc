#include "monitor/bus_publisher.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>

#include "idl/bus.h"
#include "idl/host_clock.h"

namespace flotilla::monitor {

namespace {

class Publisher final : public BusPublisher {
 public:
  Publisher(bus::Participant pp, uint32_t run_id, int per_process)
      : pp_(std::move(pp)), run_id_(run_id), per_process_(std::max(1, per_process)) {}

  Status Init(const std::string& plan) {
    const std::vector<std::string> none, world = {bus::kWorldPartition};
    struct Want {
      bus::Entity* e;
      bus::Topic t;
      const std::vector<std::string>* parts;
    };
    for (const Want& w : {Want{&status_w_, bus::Topic::kRobotStatus, &none},
                          Want{&event_w_, bus::Topic::kRuleEvent, &world},
                          Want{&pose_w_, bus::Topic::kPose, &none},
                          Want{&wstatus_w_, bus::Topic::kWorldStatus, &none},
                          Want{&clock_w_, bus::Topic::kClock, &none},
                          Want{&info_w_, bus::Topic::kRunInfo, &none}}) {
      auto e = pp_.Writer(w.t, *w.parts);
      if (!e.ok()) return e.status();
      *w.e = std::move(e).value();
    }
    flotilla_dds_RunInfo info{};
    info.run_id = run_id_;
    info.plan._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(plan.data()));
    info.plan._length = info.plan._maximum = static_cast<uint32_t>(plan.size());
    info.plan._release = false;
    if (dds_write(info_w_.get(), &info) != DDS_RETCODE_OK) return Status::Unavailable("cannot publish the run's description");
    return Status::Ok();
  }

  void Publish(const BusBatch& b) override {
    for (const pb::WorldStatus& w : b.worlds) {
      flotilla_dds_WorldStatus s{};
      s.run_id = run_id_;
      s.sim_time_ns = w.sim_time_ns();
      s.state = static_cast<uint8_t>(w.state());
      s.reason = static_cast<uint8_t>(w.reason());
      s.real_time_factor = w.real_time_factor();
      s.robots_expected = w.robots_expected();
      s.robots_discovered = w.robots_discovered();
      s.robots_alive = w.robots_alive();
      s.yield = w.yield();
      s.max_yield = w.max_yield();
      s.encounters = w.encounters();
      s.contacts = w.contacts();
      s.links = w.links();
      s.unlinks = w.unlinks();
      s.wrong_structures = w.wrong_structures();
      s.bonds_lost = w.bonds_lost();
      s.timeout_releases = w.timeout_releases();
      s.stale_firings = w.stale_firings();
      s.label_resets = w.label_resets();
      s.halves = w.halves();
      dds_write(wstatus_w_.get(), &s);
    }
    for (const pb::Clock& c : b.clocks) {
      flotilla_dds_Clock k{};
      k.run_id = run_id_;
      k.sim_time_ns = c.sim_time_ns();
      k.real_time_factor = c.real_time_factor();
      k.state = static_cast<uint8_t>(c.state());
      k.reason = static_cast<uint8_t>(c.reason());
      k.robots_alive = c.robots_alive();
      dds_write(clock_w_.get(), &k);  // no boot id: nobody takes it as the exact clock
    }
    for (const pb::RobotStatus& r : b.statuses) {
      flotilla_dds_RobotStatus s{};
      s.robot_id = r.robot_id();
      if (r.lost()) {
        dds_dispose(status_w_.get(), &s);  // the robot's instance goes, as a dead process's does
        continue;
      }
      s.label_a = r.label_a();
      s.label_n = static_cast<uint8_t>(r.label_n());
      s.latched_mask = static_cast<uint8_t>(r.latched_mask());
      s.bonded_mask = static_cast<uint8_t>(r.bonded_mask());
      s.connectors = static_cast<uint16_t>(r.connectors());
      s.sim_time_ns = r.sim_time_ns();
      s.seq = r.seq();
      s.busy = r.busy();
      s.committed = r.committed();
      s.aborted = r.aborted();
      s.bus_hop_us = r.bus_hop_us();
      for (int k = 0; k < bus::kMaxConnectors; ++k) s.peer[k] = bus::kNoRobot;
      for (const pb::Peer& p : r.peer()) {
        if (p.slot() < 1 || p.slot() > static_cast<uint32_t>(bus::kMaxConnectors)) continue;
        s.peer[p.slot() - 1] = p.robot();
        s.peer_slot[p.slot() - 1] = static_cast<uint8_t>(p.peer_slot());
      }
      dds_write(status_w_.get(), &s);
    }
    for (const pb::RuleEvent& e : b.events) {
      flotilla_dds_RuleEvent r{};
      r.robot = e.robot();
      r.txn = e.txn();
      r.kind = static_cast<uint8_t>(e.kind());
      r.rule = e.rule();
      r.swapped = e.swapped();
      r.coordinator = e.coordinator();
      r.slot = static_cast<uint8_t>(e.slot());
      r.peer = e.peer();
      r.before_a = e.before_a();
      r.before_n = static_cast<uint16_t>(e.before_n());
      r.after_a = e.after_a();
      r.after_n = static_cast<uint16_t>(e.after_n());
      r.sim_time_ns = e.sim_time_ns();
      r.seq = e.seq();
      dds_write(event_w_.get(), &r);
    }
    for (const pb::PoseBlock& p : b.poses) {
      flotilla_dds_PoseBlock d{};
      d.first_robot = p.first_robot();
      d.count = static_cast<uint16_t>(std::min({p.x_m_size(), p.y_m_size(), p.yaw_rad_size(), bus::kPoseBlock}));
      d.sim_time_ns = p.sim_time_ns();
      d.wall_ns = bus::MonotonicNs();  // stamped now: this host's clock, for latency
      for (int k = 0; k < d.count; ++k) {
        d.x_m[k] = p.x_m(k);
        d.y_m[k] = p.y_m(k);
        d.yaw_rad[k] = p.yaw_rad(k);
      }
      dds_write(pose_w_.get(), &d);
    }
    for (const pb::LatchState& l : b.latches) {
      flotilla_dds_LatchState s{};
      s.robot = l.robot();
      s.slot = static_cast<uint8_t>(l.slot());
      s.peer = l.peer();
      s.peer_slot = static_cast<uint8_t>(l.peer_slot());
      s.contact = l.contact();
      s.state = static_cast<uint8_t>(l.state());
      s.sim_time_ns = l.sim_time_ns();
      dds_write(LatchWriter(static_cast<int>(l.robot()) / per_process_), &s);
    }
  }

 private:
  dds_entity_t LatchWriter(int host) {
    auto it = latch_w_.find(host);
    if (it == latch_w_.end()) {
      auto w = pp_.Writer(bus::Topic::kLatchState, {bus::HostPartition(host)});
      if (!w.ok()) return 0;
      it = latch_w_.emplace(host, std::move(w).value()).first;
    }
    return it->second.get();
  }

  bus::Participant pp_;
  const uint32_t run_id_;
  const int per_process_;
  bus::Entity status_w_, event_w_, pose_w_, wstatus_w_, clock_w_, info_w_;
  std::map<int, bus::Entity> latch_w_;
};

}  // namespace

StatusOr<std::unique_ptr<BusPublisher>> BusPublisher::Create(uint32_t domain, uint32_t run_id, const std::string& plan,
                                                             int robots_per_process) {
  // Named as a replay: a live world on the domain sees another run and
  // refuses to start beside it.
  auto pp = bus::Participant::Create(domain, {1.0, {bus::Role::kReplay, run_id, -1}, std::nullopt});
  if (!pp.ok()) return pp.status();
  auto p = std::make_unique<Publisher>(std::move(pp).value(), run_id, robots_per_process);
  if (Status st = p->Init(plan); !st.ok()) return st;
  return std::unique_ptr<BusPublisher>(std::move(p));
}

}  // namespace flotilla::monitor
