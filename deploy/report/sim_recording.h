// `flotilla sim --level agents --record FILE`: one in-process run written
// as the same recording a swarm of processes makes (monitor/recorder.h),
// from what the agent level shows as it goes (world/agent_trace.h): robot
// statuses, rule events, the world's counts, poses in the tank, snapshots
// and the tank's scene, so that a simulated run replays in the same
// dashboard (`flotilla replay`) and opens in the same tools. Simulated
// time stands in for wall time: snapshots come every simulated second.
#pragma once

#include <memory>
#include <string>

#include "deploy/io/scenario_io.h"
#include "monitor/recorder.h"
#include "monitor/tracker.h"
#include "world/agent_trace.h"

namespace flotilla::deploy {

class SimRecording final : public world::AgentTrace {
 public:
  static StatusOr<std::unique_ptr<SimRecording>> Create(const std::string& path, const SimSetup& s);

  void OnRobot(double t, const world::TraceRobot& r) override;
  void OnApplied(double t, int robot, int peer, const agent::Effects::Applied& ap) override;
  void OnReset(double t, int robot, synth::Label before) override;
  void OnBondLost(double t, int a, int sa, int b, int sb) override;
  void OnTick(double t, const world::TraceWorld& w, const std::vector<world::Pose>& poses) override;
  // The tank's poses ten times a simulated second; the well-mixed world
  // has none, and changes more slowly.
  double every_s() const override { return desc_.spatial ? 0.1 : 10.0; }

  // Writes what is left and closes the file; the first error of the run, if any.
  Status Close();

 private:
  SimRecording(monitor::RunDescription d, std::unique_ptr<monitor::Recorder> r);
  void Flush(double t);

  monitor::RunDescription desc_;
  std::unique_ptr<monitor::Recorder> recorder_;
  std::unique_ptr<monitor::Tracker> tracker_;
  monitor::BusBatch batch_;
  Status error_;
  uint64_t seq_ = 0;
};

}  // namespace flotilla::deploy
