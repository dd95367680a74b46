// What a robot process measured and how it ended (agent-K.json, the
// launcher's summary, the benchmarks). Plain data: the DDS adapter
// (robot_host.h) fills it.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "agent/controller.h"

namespace flotilla::agent {

// What a host measured, for the run folder and the benchmark.
struct HostStats {
  uint64_t messages_sent = 0, messages_delivered = 0, messages_dropped = 0;
  uint64_t relayed = 0;  // sent through the world while the direct writer was not matched yet
  uint64_t contacts = 0, releases = 0, halves = 0;
  // Wall-clock hop latency of each delivered message minus its emulated
  // delay (scaled to wall time): what the bus and the host add.
  std::vector<double> hop_excess_s;
  // |arrival in simulated time - the deliver time the sender chose|.
  std::vector<double> delay_error_s;
  // Wall-clock time from the sender's write until this host took the
  // message off the bus: the bus hop alone (comparable to ddsperf's).
  std::vector<double> bus_hop_s;
  uint64_t early = 0;     // messages that arrived before the world's notice of their contact
  uint64_t handoffs = 0;  // link data the listener left to the main thread (it held the lock)
  uint64_t hop_samples_seen = 0;   // every delivered message, kept or not
  uint64_t late_hops = 0;          // of them, later than HostConfig.late_hop_s beyond their delay
  double discovered_after_s = -1;  // wall seconds from start until the clock ran
  ControllerCounters counters;     // summed over the hosted robots
  // Samples refused ("topic: why" -> count): not from the world or the
  // sender's process, out of range, impossible labels, replayed, floods.
  std::map<std::string, uint64_t> rejected;
};

enum class HostEnd { kStopped, kWorldGone, kInterrupted };

}  // namespace flotilla::agent
