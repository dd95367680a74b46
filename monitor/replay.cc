#include "monitor/replay.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "monitor/recorder.h"

namespace flotilla::monitor {

namespace {

constexpr uint64_t kSecond = 1'000'000'000;
constexpr uint64_t kLongJump = 60 * kSecond;  // further than this, a step seeks instead of playing through

int64_t Monotonic() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

template <typename M>
bool Parse(const mcap::Message& m, M& out) {
  return out.ParseFromArray(m.data.data(), static_cast<int>(m.data.size()));
}

}  // namespace

StatusOr<std::unique_ptr<Replay>> Replay::Open(std::unique_ptr<McapReader> reader, double run_factor, ReplayOptions o) {
  if (!o.now) o.now = Monotonic;
  if (!(o.speed > 0)) o.speed = run_factor > 0 ? run_factor : 1;
  std::unique_ptr<Replay> r(new Replay(std::move(reader), std::move(o)));
  const McapReader& m = *r->reader_;
  for (const char* t : {topics::kRobotStatus, topics::kRuleEvent, topics::kPose, topics::kWorldStatus}) {
    if (auto ch = m.ChannelByTopic(t)) r->state_channels_.insert(*ch);
  }
  if (r->state_channels_.empty()) return Status::InvalidArgument(m.integrity().what.empty() ? "it holds no run" : m.integrity().what);
  // Handed out too (to Foxglove clients and a replay published on a
  // domain), though the tracker does not need them.
  for (const char* t : {topics::kClock, topics::kLatchState, topics::kIntervention}) {
    if (auto ch = m.ChannelByTopic(t)) r->state_channels_.insert(*ch);
  }
  r->snapshot_ch_ = m.ChannelByTopic(topics::kSnapshot).value_or(0);
  r->event_ch_ = m.ChannelByTopic(topics::kRuleEvent).value_or(0);
  r->world_ch_ = m.ChannelByTopic(topics::kWorldStatus).value_or(0);
  r->intervention_ch_ = m.ChannelByTopic(topics::kIntervention).value_or(0);
  r->start_ = 0;
  r->end_ = m.statistics().message_end_time;
  r->pos_ = r->start_;
  r->speed_ = r->o_.speed;
  r->playing_ = !r->o_.start_paused;
  r->last_wall_ = r->o_.now();
  return r;
}

Replay::Replay(std::unique_ptr<McapReader> r, ReplayOptions o) : reader_(std::move(r)), o_(std::move(o)) {}

Status Replay::ReadSpan(uint64_t from, uint64_t to, BusBatch& out) const {
  if (to <= from) return Status::Ok();
  return reader_->Read(from, to, [&](const mcap::Message& m) {
    const std::string& topic = reader_->channels().at(m.channel_id).topic;
    if (topic == topics::kRobotStatus) {
      if (!Parse(m, out.statuses.emplace_back())) out.statuses.pop_back(), ++out.rejected;
    } else if (topic == topics::kRuleEvent) {
      if (Parse(m, out.events.emplace_back())) {
        out.event_unix_ns.push_back(static_cast<int64_t>(m.publish_time));
      } else {
        out.events.pop_back();
        ++out.rejected;
      }
    } else if (topic == topics::kPose) {
      if (!Parse(m, out.poses.emplace_back())) out.poses.pop_back(), ++out.rejected;
    } else if (topic == topics::kWorldStatus) {
      if (!Parse(m, out.worlds.emplace_back())) out.worlds.pop_back(), ++out.rejected;
    } else if (topic == topics::kClock) {
      if (!Parse(m, out.clocks.emplace_back())) out.clocks.pop_back(), ++out.rejected;
    } else if (topic == topics::kLatchState) {
      if (!Parse(m, out.latches.emplace_back())) out.latches.pop_back(), ++out.rejected;
    } else if (topic == topics::kIntervention) {
      if (!Parse(m, out.interventions.emplace_back())) out.interventions.pop_back(), ++out.rejected;
    }
    return true;
  }, &state_channels_);
}

std::optional<pb::Snapshot> Replay::SnapshotBefore(uint64_t t) const {
  if (snapshot_ch_ == 0) return std::nullopt;
  const std::set<uint16_t> only = {snapshot_ch_};
  for (uint64_t window = kSecond;; window *= 4) {
    const uint64_t from = t > window ? t - window : 0;
    std::optional<pb::Snapshot> last;
    const Status st = reader_->Read(from, t + 1, [&](const mcap::Message& m) {
      pb::Snapshot s;
      if (Parse(m, s)) last = std::move(s);
      return true;
    }, &only);
    if (!st.ok()) {
      spdlog::warn("replay: {}", st.message());
      return std::nullopt;
    }
    if (last || from == 0) return last;
  }
}

std::optional<uint64_t> Replay::FindForward(uint64_t from, const std::set<uint16_t>& channels,
                                            const std::function<bool(const mcap::Message&)>& hit) const {
  for (uint64_t window = kSecond; from <= end_; from += window, window *= 2) {
    std::optional<uint64_t> found;
    const Status st = reader_->Read(from, from + window, [&](const mcap::Message& m) {
      if (!hit(m)) return true;
      found = m.log_time;
      return false;
    }, &channels);
    if (!st.ok()) return std::nullopt;
    if (found) return found;
  }
  return std::nullopt;
}

void Replay::Poll(int64_t timeout_ns, BusBatch& out) {
  if (!seek_ && timeout_ns > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(std::min(timeout_ns, o_.max_wait_ns)));
  const int64_t now = o_.now();
  const int64_t elapsed = std::max<int64_t>(0, now - last_wall_);
  last_wall_ = now;
  out.wall_ns = now;
  out.unix_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                    std::chrono::system_clock::now().time_since_epoch()).count();
  Status st;
  if (seek_) {
    // The snapshot before the time, as a fresh start; then up to the time.
    const uint64_t t = std::min(*seek_, end_);
    seek_.reset();
    out.reset = true;
    uint64_t from = start_;
    if (auto snap = SnapshotBefore(t)) {
      for (const pb::RobotStatus& r : snap->robot()) out.statuses.push_back(r);
      if (snap->has_world()) out.worlds.push_back(snap->world());
      for (const pb::PoseBlock& p : snap->pose()) out.poses.push_back(p);
      if (snap->has_tracker()) out.restore = snap->tracker();
      from = static_cast<uint64_t>(std::max<int64_t>(0, snap->sim_time_ns())) + 1;
    }
    // What follows the snapshot comes in a second batch (after the restore).
    pending_.emplace(from, t + 1);
    pos_ = t + 1;
    return;
  }
  if (pending_) {
    st = ReadSpan(pending_->first, pending_->second, out);
    pending_.reset();
  } else if (step_to_) {
    st = ReadSpan(pos_, *step_to_ + 1, out);
    pos_ = *step_to_ + 1;
    step_to_.reset();
  } else if (playing_) {
    const auto advance = static_cast<uint64_t>(static_cast<double>(elapsed) * speed_);
    const uint64_t to = std::min(end_ + 1, pos_ + std::max<uint64_t>(advance, 1));
    st = ReadSpan(pos_, to, out);
    pos_ = to;
    if (pos_ > end_) playing_ = false;  // the end: it stands there
  }
  if (!st.ok()) spdlog::warn("replay: {}", st.message());
  if (!out.worlds.empty()) last_world_ = out.worlds.back();
}

void Replay::Play() {
  if (pos_ > end_) Seek(0);  // from the start again
  playing_ = true;
  note_.clear();
}
void Replay::Pause() {
  playing_ = false;
  note_.clear();
}
void Replay::SetSpeed(double s) {
  if (s > 0 && std::isfinite(s)) speed_ = std::min(s, 1e6);
}
void Replay::Seek(double t_s) {
  if (!std::isfinite(t_s)) return;
  note_.clear();
  seek_ = static_cast<uint64_t>(std::clamp(t_s, 0.0, static_cast<double>(end_) * 1e-9) * 1e9);
}

std::string Replay::NothingAfter(const char* what) const {
  char at[32];
  std::snprintf(at, sizeof at, "%.1f", static_cast<double>(std::min(pos_, end_)) * 1e-9);
  return std::string("no ") + what + " after " + at + " s";
}

void Replay::StepToNextEvent() {
  playing_ = false;
  note_.clear();
  const std::set<uint16_t> only = {event_ch_};
  const auto t = event_ch_ == 0 ? std::nullopt : FindForward(pos_, only, [](const mcap::Message&) { return true; });
  if (!t) {
    note_ = NothingAfter("rule event");
    return;
  }
  if (*t - pos_ > kLongJump) {
    seek_ = *t;
  } else {
    step_to_ = *t;
  }
}

bool Replay::SeekToNextFault() {
  playing_ = false;
  note_.clear();
  std::set<uint16_t> channels;
  if (event_ch_) channels.insert(event_ch_);
  if (world_ch_) channels.insert(world_ch_);
  if (intervention_ch_) channels.insert(intervention_ch_);
  pb::WorldStatus before = last_world_;
  const auto t = FindForward(pos_, channels, [&](const mcap::Message& m) {
    if (m.channel_id == intervention_ch_) return true;  // listed with the faults
    if (m.channel_id == event_ch_) {
      pb::RuleEvent e;
      return Parse(m, e) && e.kind() >= 3;  // a label reset, a bond lost, a robot given up or started again
    }
    pb::WorldStatus w;
    if (!Parse(m, w)) return false;
    const bool rose = w.wrong_structures() > before.wrong_structures() || w.stale_firings() > before.stale_firings();
    before = w;
    return rose;
  });
  if (!t) {
    note_ = NothingAfter("fault");
    return false;
  }
  seek_ = *t;
  return true;
}

void Replay::Command(const nlohmann::json& c, uint32_t) {
  const std::string op = c.value("op", "");
  const double value = c.contains("value") && c["value"].is_number() ? c["value"].get<double>() : 0;
  if (op == "play" || op == "resume") Play();
  if (op == "pause" || op == "stop") Pause();
  if (op == "speed" || op == "rate") SetSpeed(value);
  if (op == "seek" && c.contains("t") && c["t"].is_number()) Seek(c["t"].get<double>());
  if (op == "step") StepToNextEvent();
  if (op == "next_fault") SeekToNextFault();
}

std::optional<TimelineState> Replay::timeline() const {
  TimelineState s;
  s.start_s = static_cast<double>(start_) * 1e-9;
  s.end_s = static_cast<double>(end_) * 1e-9;
  s.position_s = static_cast<double>(std::min(pos_, end_)) * 1e-9;
  s.playing = playing_;
  s.speed = speed_;
  s.note = note_;
  return s;
}

}  // namespace flotilla::monitor
