// The monitor: a passive observer of a run's DDS domain (BusObserver), the
// tracker of its assembly, and the dashboard's web server, on one thread
// (the server's own threads only queue commands and send scenes). It may
// start before, during or after the launch of a run: without a run it
// waits; it learns the run from its description on the bus (or is given
// it), catches up from the robots' latest statuses, and starts over when a
// new run begins on the domain.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "monitor/recorder.h"
#include "monitor/run_description.h"
#include "monitor/source.h"
#include "monitor/bus_observer.h"
#include "monitor/web_server.h"
#include "synth/status.h"

namespace flotilla::monitor {

struct MonitorOptions {
  uint32_t domain = 0;
  // The run, if known before any sample (read from its run folder); runs
  // announced on the bus are described by `describe`.
  std::optional<RunDescription> run;
  // A serialized RunPlan to its description; errors make the run ignored.
  std::function<StatusOr<RunDescription>(const std::string& plan)> describe;
  // A live intervention the page asks for ({"robots", "action": link |
  // restore-link | kill, "delay", "loss", ...}) as the world reads it, on
  // the run of `plan` (a serialized RunPlan). Unset: the page cannot make one.
  std::function<StatusOr<std::string>(const nlohmann::json& request, const std::string& plan)> intervention_of;
  bool web = true;            // serve the dashboard
  WebOptions web_options;
  double frame_rate_hz = 30;  // scenes pushed to the browsers per second, at most
  bool controls = true;       // false: pause, resume, factor and stop are refused
  // Record the run (the first one seen, if several) as MCAP.
  std::optional<RecorderOptions> record;
  BusObserverOptions bus;
  // Where samples come from instead of the bus (a replay); then `run`
  // must be given.
  std::shared_ptr<Source> source;
};

struct MonitorStats {
  uint64_t scenes = 0;
  uint64_t statuses = 0, events = 0, pose_blocks = 0, rejected = 0;
  WebStats web;
  uint64_t recorded = 0;  // messages written to the recording
  Status record_error;    // the recording's first error, if any
};

class Monitor {
 public:
  // Joins the domain and listens; fails if the address is taken.
  static StatusOr<std::unique_ptr<Monitor>> Start(MonitorOptions options);
  virtual ~Monitor() = default;
  virtual std::string url() const = 0;
  virtual bool token_required() const = 0;
  // Runs until `stop`; then closes the recording.
  virtual void Run(const std::atomic<bool>& stop) = 0;
  virtual MonitorStats stats() const = 0;
};

}  // namespace flotilla::monitor
