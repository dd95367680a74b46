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
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "agent/controller.h"
#include "agent/host_stats.h"
#include "agent/intervention.h"
#include "agent/link_model.h"
#include "idl/bus.h"
#include "idl/run_defaults.h"
#include "synth/ruleset.h"
#include "synth/status.h"

namespace flotilla::agent {

struct HostConfig {
  uint32_t domain = 0;
  uint32_t run_id = 0;
  int host = 0;               // this process's index: its partition is bus::HostPartition(host, mailbox_group)
  int mailbox_group = 1;      // processes sharing a partition (bus::MailboxGroup)
  int robots_per_host = 1;    // robot r lives on host r / robots_per_host
  int modules = 0;            // robots in the swarm
  const synth::Ruleset* rules = nullptr;
  ControllerOptions controller;
  LinkOptions link;
  uint64_t seed = 1;
  double liveliness_lease_s = run_defaults::kLivelinessLeaseS;
  // Real time: a link message delivered later (wall) than its emulated
  // delay by more than this is counted late (RobotStatus.late_hops).
  double late_hop_s = run_defaults::kLateHopS;
  // Robot-to-robot writers (false under hub discovery, where processes never
  // discover each other: every link message goes through the world's relay).
  bool direct_links = true;
  // A secure run's credentials of this process (deploy/launch/run_security.h).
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
  // The run's schedule (agent/intervention.h): the link each hop takes, and
  // when this process is killed (it kills itself then, as a fault).
  std::vector<Intervention> interventions;
  // Started again (swarm.restart "fresh"): a kill already past when its
  // clock runs is the one that killed it before, not its own.
  bool restarted = false;
  // Reads a live intervention as the world wrote it on flotilla_intervention
  // (an AppliedIntervention: the wire format is the adapter's caller's, so
  // that this library needs no Protobuf); the world's own are checked too.
  std::function<StatusOr<Intervention>(const uint8_t* data, size_t size)> parse_intervention;
};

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
