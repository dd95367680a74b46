#include "monitor/monitor.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <mutex>
#include <unordered_map>
#include <nlohmann/json.hpp>

#include "idl/bus.h"
#include "idl/host_clock.h"
#include "monitor/bus_observer.h"
#include "monitor/loss_hold.h"
#include "monitor/observations.h"
#include "monitor/scene.h"
#include "monitor/scene_update.h"
#include "monitor/tracker.h"

namespace flotilla::monitor {

namespace {

constexpr int64_t kKeepAliveNs = 1'000'000'000;  // a scene at least this often, even if nothing changed

int64_t UnixNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Foxglove channel ids, stable across runs.
enum class FoxgloveTopic : uint32_t {
  kRobotStatus = 1,
  kRuleEvent,
  kWorldStatus,
  kClock,
  kLatchState,
  kPose,
  kScene,
  kIntervention,
};

// A live run's bus as a source: the dashboard's controls become run
// controls for the world.
class BusSource final : public Source {
 public:
  explicit BusSource(std::unique_ptr<BusObserver> bus) : bus_(std::move(bus)) {}
  void Poll(int64_t timeout_ns, BusBatch& out) override { bus_->Poll(timeout_ns, out); }
  int writers_matched() const override { return bus_->writers_matched(); }
  void Command(const nlohmann::json& c, uint32_t run_id) override {
    const std::string op = c.value("op", "");
    uint8_t command = 0;
    double factor = 0;
    if (op == "stop") command = bus::kStop;
    if (op == "pause") command = bus::kPause;
    if (op == "resume") command = bus::kResume;
    if (op == "rate") {
      factor = c.contains("value") && c["value"].is_number() ? c["value"].get<double>() : 0;
      if (!(factor > 0 && factor <= bus::kMaxRealTimeFactor)) return;
      command = bus::kSetFactor;
    }
    if (command == 0) return;
    spdlog::info("run {}: {} {}", run_id, op, command == bus::kSetFactor ? std::to_string(factor) : "");
    if (Status st = bus_->Send(run_id, command, factor); !st.ok()) spdlog::warn("{}", st.message());
  }
  Status Intervene(const std::string& intervention, uint32_t run_id) override {
    return bus_->Send(run_id, bus::kIntervene, 0, intervention);
  }

 private:
  std::unique_ptr<BusObserver> bus_;
};

class Impl final : public Monitor {
 public:
  explicit Impl(MonitorOptions o) : o_(std::move(o)) {}

  Status Init() {
    if (o_.source) {
      source_ = o_.source;
    } else {
      auto bus = BusObserver::Create(o_.domain, o_.bus);
      if (!bus.ok()) return bus.status();
      source_ = std::make_shared<BusSource>(std::move(bus).value());
    }
    if (o_.web) {
      auto web = WebServer::Start(o_.web_options, [this](const std::string& json) { Queue(json); });
      if (!web.ok()) return web.status();
      web_ = std::move(web).value();
    }
    if (o_.run) Describe(std::move(*o_.run));
    o_.run.reset();
    return Status::Ok();
  }

  std::string url() const override { return web_ ? web_->url() : std::string(); }
  bool token_required() const override { return web_ && web_->token_required(); }

  MonitorStats stats() const override {
    MonitorStats s = stats_;
    if (web_) s.web = web_->stats();
    if (recorder_) s.recorded = recorder_->stats().messages;
    return s;
  }

  void Run(const std::atomic<bool>& stop) override {
    const int64_t period = static_cast<int64_t>(1e9 / std::clamp(o_.frame_rate_hz, 1.0, 240.0));
    int64_t next_frame = bus::MonotonicNs();
    BusBatch batch;
    while (!stop.load()) {
      const int64_t now = bus::MonotonicNs();
      batch.Clear();
      const int64_t wake = std::min({next_frame, now + period, holds_.next_due_ns()});
      source_->Poll(std::max<int64_t>(0, wake - now), batch);
      const bool poses = !batch.poses.empty();
      Apply(batch);
      RunCommands();
      const int64_t t = bus::MonotonicNs();
      ReleaseLosses(t, false);
      // New poses go out at once (pose-to-paint latency), others at the
      // frame rate; never two scenes closer than half a frame.
      if (t >= next_frame || (poses && t - last_made_ >= period / 2)) {
        Publish(t);
        next_frame = t + period;
      }
    }
    HearTheEnd();
    ReleaseLosses(bus::MonotonicNs(), true);
    EndWithTheRun();
    CloseRecording();
  }

 private:
  // A recording monitor stopped (the launcher stops it once the robots are
  // gone): the world's last status may still be on its way on a busy
  // machine, and without it the recording would not end with the run. Heard
  // for a bounded while; a world that died says nothing more.
  void HearTheEnd() {
    constexpr int64_t kHearEndNs = 3'000'000'000;
    if (!tracker_ || o_.source || !o_.record || tracker_->run_ended()) return;
    const int64_t until = bus::MonotonicNs() + kHearEndNs;
    BusBatch batch;
    for (int64_t now = bus::MonotonicNs(); now < until && !tracker_->run_ended(); now = bus::MonotonicNs()) {
      batch.Clear();
      source_->Poll(std::min<int64_t>(until - now, 100'000'000), batch);
      Apply(batch);
    }
  }

  // The monitor closes after a run that ended: every robot whose leaving it
  // has not heard yet (it is stopped soon after the robots) ends with the
  // run, so that the page's last scene and the recording's end, and every
  // replay of it, are the run's end whatever reached the monitor last.
  void EndWithTheRun() {
    if (!tracker_ || !tracker_->run_ended() || o_.source) return;
    BusBatch last;
    last.wall_ns = bus::MonotonicNs();
    last.unix_ns = UnixNs();
    const int64_t now_ns = std::llround(tracker_->now() * 1e9);
    for (const auto& [id, st] : last_status_) {
      const RobotView& v = tracker_->robots()[id];  // ids in last_status_ are the run's
      if (v.ended || v.lost) continue;               // a robot lost mid-run stays lost
      pb::RobotStatus e = st;
      e.set_ended(true);
      e.set_sim_time_ns(std::max(now_ns, st.sim_time_ns()));
      last.statuses.push_back(std::move(e));
    }
    if (last.statuses.empty()) return;
    Apply(last);
    Publish(last.wall_ns);
  }

  // Leavings whose grace is over (all of them with `all`, or once the end
  // was heard) told: a loss during the run, the robot's end after it.
  void ReleaseLosses(int64_t now, bool all) {
    if (holds_.empty() || !tracker_) return;
    BusBatch b;
    b.wall_ns = now;
    b.unix_ns = UnixNs();
    b.statuses = holds_.Release(now, all || tracker_->run_ended());
    if (b.statuses.empty()) return;
    Apply(b, /*hold_losses=*/false);
  }

  void CloseRecording() {
    if (!recorder_) return;
    if (Status st = recorder_->Close(); !st.ok()) {
      spdlog::error("recording {}: {}", recorder_->path(), st.message());
      if (stats_.record_error.ok()) stats_.record_error = st;
    }
    stats_.recorded = recorder_->stats().messages;
    recorder_.reset();
    record_done_ = true;
  }

  void StartRecording() {
    if (!o_.record || recorder_ || record_done_) return;
    auto r = Recorder::Create(*o_.record, *desc_, desc_->plan);
    if (!r.ok()) {
      spdlog::error("cannot record the run: {}", r.status().message());
      stats_.record_error = r.status();
      record_done_ = true;
      return;
    }
    recorder_ = std::move(r).value();
    spdlog::info("recording run {} into {}", desc_->run_id, recorder_->path());
  }

  void Describe(RunDescription d) {
    // One recording holds one run: a later run on the domain is watched,
    // not recorded.
    CloseRecording();
    tracker_.reset();  // it refers to the old description
    desc_ = std::make_unique<RunDescription>(std::move(d));
    tracker_ = std::make_unique<Tracker>(desc_->ruleset, desc_->target, desc_->modules);
    hello_ = std::make_shared<const std::string>(HelloJson(*desc_, token_required(), o_.controls));
    ++run_version_;
    poses_ = {};
    last_.reset();
    last_status_.clear();
    holds_.Clear();  // the old run's
    state_.joined_at_s = -1;
    spdlog::info("run {} ({}): {} robots, {}", desc_->run_id, desc_->name, desc_->modules,
                 desc_->spatial ? "tank" : "well-mixed");
    StartRecording();
    if (web_) web_->FoxgloveAdvertise(FoxgloveChannels(*desc_));
  }

  // The channels Foxglove clients may subscribe to: a recording's topics.
  // (A channel is offered only if the run can send on it.)
  static std::vector<FoxgloveChannel> FoxgloveChannels(const RunDescription& run) {
    struct Ch {
      FoxgloveTopic id;
      const char* topic;
      const google::protobuf::Descriptor* type;
    };
    std::vector<Ch> all = {{FoxgloveTopic::kRobotStatus, topics::kRobotStatus, pb::RobotStatus::descriptor()},
                           {FoxgloveTopic::kRuleEvent, topics::kRuleEvent, pb::RuleEvent::descriptor()},
                           {FoxgloveTopic::kWorldStatus, topics::kWorldStatus, pb::WorldStatus::descriptor()},
                           {FoxgloveTopic::kClock, topics::kClock, pb::Clock::descriptor()},
                           {FoxgloveTopic::kLatchState, topics::kLatchState, pb::LatchState::descriptor()}};
    if (run.interventions > 0) {
      all.push_back({FoxgloveTopic::kIntervention, topics::kIntervention, pb::AppliedIntervention::descriptor()});
    }
    if (run.spatial) {
      all.push_back({FoxgloveTopic::kPose, topics::kPose, pb::PoseBlock::descriptor()});
      all.push_back({FoxgloveTopic::kScene, topics::kScene, foxglove::SceneUpdate::descriptor()});
    }
    std::vector<FoxgloveChannel> out;
    for (const Ch& c : all) {
      out.push_back({static_cast<uint32_t>(c.id), c.topic, "protobuf", c.type->full_name(), DescriptorSetOf(c.type)});
    }
    return out;
  }

  // Everything in the batch to Foxglove clients (only when there are some).
  void PublishFoxglove(const BusBatch& b) {
    if (!web_ || web_->foxglove_clients() == 0) return;
    auto put = [&](FoxgloveTopic ch, int64_t sim_ns, const google::protobuf::Message& m) {
      web_->FoxglovePublish(static_cast<uint32_t>(ch), static_cast<uint64_t>(std::max<int64_t>(0, sim_ns)),
                            m.SerializeAsString());
    };
    for (const pb::WorldStatus& w : b.worlds) put(FoxgloveTopic::kWorldStatus, w.sim_time_ns(), w);
    for (const pb::Clock& c : b.clocks) put(FoxgloveTopic::kClock, c.sim_time_ns(), c);
    for (const pb::RobotStatus& s : b.statuses) put(FoxgloveTopic::kRobotStatus, s.sim_time_ns(), s);
    for (const pb::RuleEvent& e : b.events) put(FoxgloveTopic::kRuleEvent, e.sim_time_ns(), e);
    for (const pb::LatchState& l : b.latches) put(FoxgloveTopic::kLatchState, l.sim_time_ns(), l);
    for (const pb::AppliedIntervention& x : b.interventions) {
      put(FoxgloveTopic::kIntervention, std::llround(x.t() * 1e9), x);
    }
    for (const pb::PoseBlock& p : b.poses) {
      put(FoxgloveTopic::kPose, p.sim_time_ns(), p);
      if (desc_ && desc_->spatial) {
        put(FoxgloveTopic::kScene, p.sim_time_ns(), SceneUpdateOf(p, desc_->module_side_m, tracker_.get()));
      }
    }
  }

  void Apply(BusBatch& b, bool hold_losses = true) {
    stats_.rejected += b.rejected;
    state_.rejected += b.rejected;
    if (b.info && (!desc_ || b.info->run_id != desc_->run_id) && b.info->run_id != ignored_run_) {
      if (!o_.describe) {
        ignored_run_ = b.info->run_id;
      } else if (auto d = o_.describe(b.info->plan); d.ok()) {
        d->run_id = b.info->run_id;
        Describe(std::move(d).value());
      } else {
        spdlog::warn("run {}: cannot read its description: {}", b.info->run_id, d.status().message());
        ignored_run_ = b.info->run_id;
        ++stats_.rejected;
      }
    }
    state_.writers_matched = source_->writers_matched();
    state_.timeline = source_->timeline();
    if (!tracker_) {
      state_.bus = "waiting";
      return;
    }
    state_.bus = o_.source ? "replay" : "connected";
    if (b.reset) {
      // A replay that sought: the tracker starts over from the snapshot.
      tracker_ = std::make_unique<Tracker>(desc_->ruleset, desc_->target, desc_->modules);
      poses_ = {};
      last_status_.clear();
    }
    for (const pb::WorldStatus& w : b.worlds) {
      if (w.run_id() == desc_->run_id || desc_->run_id == 0) tracker_->OnWorldStatus(ToObs(w));
    }
    // A live run's leavings wait for the end that may follow them (LossHold).
    if (hold_losses && !o_.source && !tracker_->run_ended()) {
      holds_.Take(b.statuses, b.wall_ns, std::llround(tracker_->now() * 1e9));
    }
    for (pb::RobotStatus& s : b.statuses) {
      StampLoss(s);
      if (s.lost()) {
        tracker_->OnRobotLost(static_cast<int>(s.robot_id()), tracker_->now());
      } else {
        tracker_->OnRobotStatus(ToObs(s));
      }
    }
    const double wall_s = static_cast<double>(b.wall_ns) * 1e-9;
    const bool own_walls = b.event_unix_ns.size() == b.events.size();
    for (size_t i = 0; i < b.events.size(); ++i) {
      tracker_->OnRuleEvent(ToObs(b.events[i], own_walls ? static_cast<double>(b.event_unix_ns[i]) * 1e-9 : wall_s));
    }
    for (const pb::AppliedIntervention& x : b.interventions) tracker_->OnIntervention(x.t(), x.description());
    for (const pb::PoseBlock& p : b.poses) {
      auto span = [](const google::protobuf::RepeatedField<double>& f) {
        return std::span<const double>(f.data(), static_cast<size_t>(f.size()));
      };
      tracker_->OnPoses(static_cast<int>(p.first_robot()), span(p.x_m()), span(p.y_m()), span(p.yaw_rad()));
      poses_.stamp_ns = std::max(poses_.stamp_ns, p.wall_ns());
    }
    if (!b.poses.empty()) ++poses_.seq;
    if (b.restore) tracker_->Restore(*b.restore);
    stats_.statuses += b.statuses.size();
    stats_.events += b.events.size();
    stats_.pose_blocks += b.poses.size();
    tracker_->Settle();
    PublishFoxglove(b);
    if (recorder_) {
      if (Status st = recorder_->Record(b, tracker_.get()); !st.ok()) {
        // A full disk: what was written stays readable; the run goes on.
        spdlog::error("recording {} stopped: {}", recorder_->path(), st.message());
        stats_.record_error = st;
        recorder_.reset();
        record_done_ = true;
      }
    }
    if (state_.joined_at_s < 0 && (!b.statuses.empty() || !b.worlds.empty())) state_.joined_at_s = tracker_->now();
  }

  // A robot's process gone has no time of its own: it gets the latest
  // heard (when its leaving was heard, if it was held). Once the run has
  // ended it is the run's end, not a loss: the robot's last state stands,
  // marked as ended, so that the page, the recording and every replay of it
  // end as the run did.
  void StampLoss(pb::RobotStatus& s) {
    const uint32_t id = s.robot_id();
    if (id >= static_cast<uint32_t>(desc_->modules)) return;
    if (!s.lost()) {
      last_status_[id] = s;
      return;
    }
    if (s.sim_time_ns() == 0) s.set_sim_time_ns(std::llround(tracker_->now() * 1e9));
    if (!tracker_->run_ended()) return;
    auto it = last_status_.find(id);
    if (it == last_status_.end()) return;  // never heard: nothing of it stands
    const int64_t t = s.sim_time_ns();
    s = it->second;
    if (!s.ended()) s.set_sim_time_ns(std::max(t, s.sim_time_ns()));
    s.set_ended(true);
    it->second = s;
  }

  void Publish(int64_t now) {
    if (!web_) return;
    if (!tracker_) {
      // No run yet: a scene without robots says so.
      if (!waiting_ || now - last_made_ > kKeepAliveNs) {
        auto s = std::make_shared<Scene>();
        s->seq = ++seq_;
        s->run_version = 0;
        s->made_ns = now;
        s->run_json = nlohmann::json{{"state", "no run"}, {"monitor", {{"bus", state_.bus}, {"domain", o_.domain}}}}.dump();
        web_->Publish(s);
        waiting_ = true;
        last_made_ = now;
      }
      return;
    }
    waiting_ = false;
    const bool changed = !last_ || last_->tables_version != tracker_->version() || last_->pose_seq != poses_.seq ||
                         last_->layout_version != tracker_->layout_version() || last_->run_version != run_version_;
    if (!changed && now - last_made_ < kKeepAliveNs) return;
    auto s = MakeScene(*tracker_, *desc_, state_, poses_, run_version_, hello_, last_.get(), ++seq_, now);
    last_ = s;
    last_made_ = now;
    ++stats_.scenes;
    web_->Publish(std::move(s));
  }

  void Queue(const std::string& json) {
    std::lock_guard<std::mutex> lock(mu_);
    if (commands_.size() < 64) commands_.push_back(json);
  }

  // The page's intervention (robots, action, link values): resolved on the
  // run's plan by the caller's `intervention_of`, signed and sent; what came
  // of it told back (the world's own answer is on the list of interventions).
  void Intervene(const nlohmann::json& c) {
    if (!o_.intervention_of) {
      state_.notice = "this monitor cannot make interventions";
      return;
    }
    auto bytes = o_.intervention_of(c, desc_->plan);
    Status st = bytes.ok() ? source_->Intervene(*bytes, desc_->run_id) : bytes.status();
    state_.notice = st.ok() ? "sent: " + c.value("action", std::string()) + " " + c.value("robots", std::string())
                            : st.message();
    spdlog::info("run {}: intervention from the page: {}", desc_->run_id, state_.notice);
  }

  void RunCommands() {
    std::deque<std::string> todo;
    {
      std::lock_guard<std::mutex> lock(mu_);
      todo.swap(commands_);
    }
    for (const std::string& text : todo) {
      const nlohmann::json c = nlohmann::json::parse(text, nullptr, false);
      if (!c.is_object() || !desc_ || !o_.controls) continue;
      if (c.value("op", "") == "intervene") {
        Intervene(c);
        continue;
      }
      source_->Command(c, desc_->run_id);
    }
  }

  MonitorOptions o_;
  std::shared_ptr<Source> source_;
  std::unique_ptr<WebServer> web_;
  std::unique_ptr<RunDescription> desc_;
  std::unique_ptr<Tracker> tracker_;
  std::unique_ptr<Recorder> recorder_;
  bool record_done_ = false;
  std::shared_ptr<const std::string> hello_;
  std::shared_ptr<const Scene> last_;
  MonitorState state_;
  PoseState poses_;
  std::unordered_map<uint32_t, pb::RobotStatus> last_status_;  // each robot's, for its end
  LossHold holds_;
  uint64_t run_version_ = 0, seq_ = 0;
  uint32_t ignored_run_ = 0;
  int64_t last_made_ = 0;
  bool waiting_ = false;
  std::mutex mu_;
  std::deque<std::string> commands_;
  MonitorStats stats_;
};

}  // namespace

StatusOr<std::unique_ptr<Monitor>> Monitor::Start(MonitorOptions options) {
  auto m = std::make_unique<Impl>(std::move(options));
  if (Status st = m->Init(); !st.ok()) return st;
  return std::unique_ptr<Monitor>(std::move(m));
}

}  // namespace flotilla::monitor
