#include "monitor/recorder.h"

#include <google/protobuf/descriptor.pb.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <functional>
#include <set>

#include "monitor/scene_update.h"

namespace flotilla::monitor {

namespace {

uint64_t NonNegative(int64_t ns) { return ns < 0 ? 0 : static_cast<uint64_t>(ns); }

// Two statuses of one robot that differ only in when they were written.
bool SameState(const pb::RobotStatus& a, const pb::RobotStatus& b) {
  pb::RobotStatus x = a, y = b;
  x.clear_sim_time_ns();
  x.clear_seq();
  x.clear_bus_hop_us();
  y.clear_sim_time_ns();
  y.clear_seq();
  y.clear_bus_hop_us();
  return x.SerializeAsString() == y.SerializeAsString();
}

}  // namespace

std::string DescriptorSetOf(const google::protobuf::Descriptor* type) {
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> seen;
  // Imports first, then the file (the order protoc writes them).
  std::function<void(const google::protobuf::FileDescriptor*)> add = [&](const google::protobuf::FileDescriptor* f) {
    if (!seen.insert(f->name()).second) return;
    for (int i = 0; i < f->dependency_count(); ++i) add(f->dependency(i));
    f->CopyTo(set.add_file());
  };
  add(type->file());
  return set.SerializeAsString();
}

StatusOr<std::unique_ptr<Recorder>> Recorder::Create(const RecorderOptions& o, const RunDescription& run,
                                                     const std::string& plan) {
  auto w = McapWriter::Create(o.path, o.mcap);
  if (!w.ok()) return w.status();
  std::unique_ptr<Recorder> r(new Recorder(std::move(w).value(), run, o));
  pb::RunPlan p;
  if (!p.ParseFromString(plan)) return Status::InvalidArgument("the run's plan does not parse");
  if (Status st = r->Put(topics::kRun, 0, 0, p); !st.ok()) return st;
  if (Status st = r->writer_->Flush(); !st.ok()) return st;
  return r;
}

Recorder::Recorder(std::unique_ptr<McapWriter> w, const RunDescription& run, const RecorderOptions& o)
    : writer_(std::move(w)), run_(run), o_(o) {}

Recorder::~Recorder() {
  if (Status st = Close(); !st.ok()) spdlog::warn("recording: {}", st.message());
}

uint16_t Recorder::Channel(const std::string& topic, const google::protobuf::Descriptor* type) {
  if (auto it = channels_.find(topic); it != channels_.end()) return it->second;
  auto s = schemas_.find(type->full_name());
  if (s == schemas_.end()) {
    s = schemas_.emplace(type->full_name(), writer_->AddSchema(type->full_name(), "protobuf", DescriptorSetOf(type))).first;
  }
  const uint16_t id = writer_->AddChannel(s->second, topic, "protobuf");
  channels_[topic] = id;
  return id;
}

Status Recorder::Put(const std::string& topic, uint64_t log_ns, uint64_t publish_ns, const google::protobuf::Message& m) {
  const uint16_t ch = Channel(topic, m.GetDescriptor());
  if (topic != topics::kSnapshot) log_ns = std::max(log_ns, after_snapshot_ns_);
  max_log_ns_ = std::max(max_log_ns_, log_ns);
  ++counts_[topic];
  return writer_->Write(ch, sequence_[ch]++, log_ns, publish_ns, m.SerializeAsString());
}

Status Recorder::Record(const BusBatch& b, const Tracker* t) {
  if (!writer_->error().ok()) return writer_->error();
  const uint64_t pub = NonNegative(b.unix_ns);
  auto put = [&](const char* topic, int64_t sim_ns, const google::protobuf::Message& m) {
    last_sim_ns_ = std::max(last_sim_ns_, sim_ns);
    return Put(topic, NonNegative(sim_ns), pub, m);
  };
  Status st;
  for (const pb::WorldStatus& w : b.worlds) {
    if (st.ok()) st = put(topics::kWorldStatus, w.sim_time_ns(), w);
    world_ = w;
  }
  for (const pb::Clock& c : b.clocks) {
    if (st.ok()) st = put(topics::kClock, c.sim_time_ns(), c);
  }
  for (const pb::RobotStatus& s : b.statuses) {
    // A status that says what the last one said (robots publish after
    // every event) adds nothing to the recording.
    auto it = robots_.find(s.robot_id());
    if (it != robots_.end() && SameState(it->second, s)) continue;
    // A lost robot has no time of its own: the latest heard.
    if (st.ok()) st = put(topics::kRobotStatus, s.lost() ? last_sim_ns_ : s.sim_time_ns(), s);
    robots_[s.robot_id()] = s;
  }
  for (const pb::RuleEvent& e : b.events) {
    if (st.ok()) st = put(topics::kRuleEvent, e.sim_time_ns(), e);
  }
  for (const pb::LatchState& l : b.latches) {
    if (st.ok()) st = put(topics::kLatchState, l.sim_time_ns(), l);
  }
  for (const pb::LinkMessage& l : b.links) {
    if (st.ok()) st = put(topics::kLink, l.deliver_ns() - l.delay_ns(), l);
  }
  for (const pb::AppliedIntervention& x : b.interventions) {
    if (st.ok()) st = put(topics::kIntervention, static_cast<int64_t>(std::llround(x.t() * 1e9)), x);
  }
  for (const pb::PoseBlock& p : b.poses) {
    if (st.ok()) st = put(topics::kPose, p.sim_time_ns(), p);
    if (st.ok() && run_.spatial) st = Scene(p, pub, t);
    poses_[p.first_robot()] = p;
  }
  if (st.ok() && b.wall_ns - last_snapshot_ns_ >= o_.snapshot_every_ns) {
    st = Snapshot(last_sim_ns_, pub, t);
    last_snapshot_ns_ = b.wall_ns;
  }
  if (st.ok() && b.wall_ns - last_flush_ns_ >= o_.flush_every_ns) {
    st = writer_->Flush();
    last_flush_ns_ = b.wall_ns;
  }
  return st;
}

// The block's robots as cubes (monitor/scene_update.h).
Status Recorder::Scene(const pb::PoseBlock& p, uint64_t publish_ns, const Tracker* t) {
  const int64_t sim = std::max<int64_t>(0, p.sim_time_ns());
  return Put(topics::kScene, NonNegative(sim), publish_ns, SceneUpdateOf(p, run_.module_side_m, t));
}

Status Recorder::Snapshot(int64_t sim_ns, uint64_t publish_ns, const Tracker* t) {
  // At or after everything logged before it, so that a seek from it reads
  // exactly what came after.
  const uint64_t at = std::max(NonNegative(sim_ns), max_log_ns_);
  after_snapshot_ns_ = at + 1;
  pb::Snapshot s;
  s.set_sim_time_ns(static_cast<int64_t>(at));
  if (t) t->Save(s.mutable_tracker());
  for (const auto& [id, r] : robots_) *s.add_robot() = r;
  *s.mutable_world() = world_;
  for (const auto& [first, p] : poses_) *s.add_pose() = p;
  return Put(topics::kSnapshot, at, publish_ns, s);
}

Status Recorder::Close() {
  if (!writer_) return Status::Ok();
  return writer_->Close();
}

}  // namespace flotilla::monitor
