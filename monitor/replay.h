// A recording played back as a source of the monitor (monitor/source.h):
// the same batches the bus would have given, paced by a timeline that the
// dashboard drives: play, pause, speed, seek to any simulated time, step to
// the next rule event, jump to the next fault. Seeking uses the index: the
// snapshot before the time (state and the tracker's counts, written every
// second), then what was recorded between it and the time; only the
// chunks of that span are read. Wall time is injected (tests drive it).
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "monitor/mcap_reader.h"
#include "monitor/source.h"

namespace flotilla::monitor {

struct ReplayOptions {
  double speed = 0;          // simulated seconds per wall second; 0: the run's own factor
  bool start_paused = false;
  // The wall clock (ns, monotonic); default CLOCK_MONOTONIC.
  std::function<int64_t()> now;
  // The longest a Poll waits (it is called at the monitor's frame rate).
  int64_t max_wait_ns = 20'000'000;
};

class Replay final : public Source {
 public:
  // `run_factor`: the recorded run's real-time factor (the default speed).
  static StatusOr<std::unique_ptr<Replay>> Open(std::unique_ptr<McapReader> reader, double run_factor,
                                                ReplayOptions o = {});

  void Poll(int64_t timeout_ns, BusBatch& out) override;
  void Command(const nlohmann::json& c, uint32_t run_id) override;
  std::optional<TimelineState> timeline() const override;

  const McapReader& reader() const { return *reader_; }
  // The timeline's controls (Command calls these).
  void Play();
  void Pause();
  void SetSpeed(double s);
  void Seek(double t_s);       // takes effect at the next Poll
  void StepToNextEvent();      // pauses at the next rule event
  bool SeekToNextFault();      // pauses just after the next fault; false if none is left

 private:
  Replay(std::unique_ptr<McapReader> r, ReplayOptions o);
  // Everything recorded in [from, to) on the channels a monitor takes.
  Status ReadSpan(uint64_t from, uint64_t to, BusBatch& out) const;
  // The snapshot at or before `t`, if any.
  std::optional<pb::Snapshot> SnapshotBefore(uint64_t t) const;
  // The first log time after `from` at which `hit` says yes, searching forward by spans.
  std::string NothingAfter(const char* what) const;  // "no fault after 12.0 s"
  std::optional<uint64_t> FindForward(uint64_t from, const std::set<uint16_t>& channels,
                                      const std::function<bool(const mcap::Message&)>& hit) const;

  std::unique_ptr<McapReader> reader_;
  ReplayOptions o_;
  std::set<uint16_t> state_channels_;
  uint16_t snapshot_ch_ = 0, event_ch_ = 0, world_ch_ = 0, intervention_ch_ = 0;
  uint64_t start_ = 0, end_ = 0;  // log time, ns
  uint64_t pos_ = 0;              // everything before it has been handed out
  bool playing_ = true;
  double speed_ = 1;
  int64_t last_wall_ = 0;
  std::optional<uint64_t> seek_;                        // a seek asked for
  std::optional<std::pair<uint64_t, uint64_t>> pending_;  // a seek's span after its snapshot
  std::optional<uint64_t> step_to_;                     // a short step forward
  pb::WorldStatus last_world_;    // the latest handed out (faults are rises in its counts)
  std::string note_;              // TimelineState::note
};

}  // namespace flotilla::monitor
