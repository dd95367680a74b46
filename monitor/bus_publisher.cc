#include "monitor/bus_publisher.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>

#include "idl/bus.h"
#include "idl/host_clock.h"
#include "idl/mirror.h"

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
      bus::FromProto(w, &s);
      s.run_id = run_id_;
      dds_write(wstatus_w_.get(), &s);
    }
    for (const pb::Clock& c : b.clocks) {
      flotilla_dds_Clock k{};
      bus::FromProto(c, &k);
      k.run_id = run_id_;
      k.boot_id_hi = k.boot_id_lo = 0;  // no boot id: nobody takes it as the exact clock
      dds_write(clock_w_.get(), &k);
    }
    for (const pb::RobotStatus& r : b.statuses) {
      flotilla_dds_RobotStatus s{};
      s.robot_id = r.robot_id();
      if (r.lost()) {
        dds_dispose(status_w_.get(), &s);  // the robot's instance goes, as a dead process's does
        continue;
      }
      bus::FromProto(r, &s);
      dds_write(status_w_.get(), &s);
      // Its process left after the run's end: its last state, then its end.
      if (r.ended()) dds_dispose(status_w_.get(), &s);
    }
    for (const pb::RuleEvent& e : b.events) {
      flotilla_dds_RuleEvent r{};
      bus::FromProto(e, &r);
      dds_write(event_w_.get(), &r);
    }
    for (const pb::PoseBlock& p : b.poses) {
      flotilla_dds_PoseBlock d{};
      bus::FromProto(p, &d);
      d.wall_ns = bus::MonotonicNs();  // stamped now: this host's clock, for latency
      dds_write(pose_w_.get(), &d);
    }
    for (const pb::LatchState& l : b.latches) {
      flotilla_dds_LatchState s{};
      bus::FromProto(l, &s);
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
