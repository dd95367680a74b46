// The flotilla-agent DDS adapter: hosts the controllers of a block of robots
// on one DDS participant (one robot per process in the default mode, many in
// the scaling mode; each is still its own robot on the bus). It turns the
// world's latch states and peers' link messages into Controller events and
// the controllers' effects into writes; the emulated link (link_model.h)
// decides at the sender when, in the world's simulated time, a message
// arrives, and the receiver holds it until its clock gets there.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "agent/controller.h"
#include "agent/link_model.h"
#include "idl/bus.h"
#include "synth/ruleset.h"
#include "synth/status.h"

namespace flotilla::agent {

struct HostConfig {
  uint32_t domain = 0;
  uint32_t run_id = 0;
  int host = 0;               // this process's index: its partition is bus::HostPartition(host)
  int robots_per_host = 1;    // robot r lives on host r / robots_per_host
  int modules = 0;            // robots in the swarm
  const synth::Ruleset* rules = nullptr;
  ControllerOptions controller;
  LinkOptions link;
  uint64_t seed = 1;
  double liveliness_lease_s = 1;
  // Robot-to-robot writers (false under hub discovery, where processes never
  // discover each other: every link message goes through the world's relay).
  bool direct_links = true;
  // A secure run's credentials of this process (deploy/run_security.h).
  std::optional<bus::SecurityFiles> security;
  // Virtual time: simulated time moves only by the world's grants, round by
  // round (PROTOCOL.md); the clock's factor does not apply.
  bool virtual_time = false;
  // Monitors started with the run (recording it). The robots announce
  // themselves (their first status, which the world's discovery waits for)
  // only once this process's rule events reach the world and each of them,
  // or after observer_wait_s (wall), as the world waits for them.
  int observers = 0;
  double observer_wait_s = 10;
};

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
  double discovered_after_s = -1;  // wall seconds from start until the clock ran
  ControllerCounters counters;     // summed over the hosted robots
  // Samples refused ("topic: why" -> count): not from the world or the
  // sender's process, out of range, impossible labels, replayed, floods.
  std::map<std::string, uint64_t> rejected;
};

enum class HostEnd { kStopped, kWorldGone, kInterrupted };

class RobotHost {
 public:
  static StatusOr<std::unique_ptr<RobotHost>> Create(const HostConfig& config);
  virtual ~RobotHost() = default;
  // Runs until the world stops the clock, the world disappears, or `stop`.
  virtual HostEnd Run(const std::atomic<bool>& stop) = 0;
  virtual const HostStats& stats() const = 0;
  // Robot ids hosted here.
  virtual int first_robot() const = 0;
  virtual int robot_count() const = 0;
};

}  // namespace flotilla::agent
