// What a sample from the bus may say, whoever sent it: the content checks
// that flotilla-agent (RobotHost) and flotilla-world (WorldHost) apply to
// every sample before it is used, on the decoded DDS types. Each returns
// nullptr when the sample holds, or why not (the "why" of its rejection
// count). Who sent it (the world, the process that hosts a robot) and when
// (the run's simulated time, sequence numbers) the hosts check themselves.
#pragma once

#include "agent/controller.h"
#include "agent/sample_limits.h"
#include "flotilla.h"

namespace flotilla::agent {

// The robots one process hosts: [first, first + count) of host `host`,
// with `robots_per_host` robots to each host of the swarm.
struct HostedRobots {
  int first = 0, count = 0;
  int host = 0, robots_per_host = 1;
  bool Hosts(uint32_t robot) const {
    const int64_t r = static_cast<int64_t>(robot) - first;
    return r >= 0 && r < count;
  }
};

// Received by the robots.
const char* ClockProblem(const flotilla_dds_Clock& s);
// Virtual time: a grant to a swarm of `hosts` processes.
const char* TimeGrantProblem(int hosts, const flotilla_dds_TimeGrant& g);
// A roster block: whole GUIDs of processes of the run (a block at most;
// `hosts` 0: the number of processes unknown, any block in range of one).
const char* RosterProblem(int hosts, const flotilla_dds_Roster& r);
const char* LatchStateProblem(const SampleLimits& limits, const HostedRobots& here, const flotilla_dds_LatchState& s);
// A link message that is not a probe (a new writer's hello, which carries
// nothing a controller reads).
const char* LinkMessageProblem(const SampleLimits& limits, const HostedRobots& here,
                               const flotilla_dds_LinkMessage& s);

// Received by the world. The robot a status, request or event is about is
// checked with the sender (SampleLimits::Robot, then its process).
const char* StatusProblem(const SampleLimits& limits, const flotilla_dds_RobotStatus& s);
const char* LatchRequestProblem(const SampleLimits& limits, const flotilla_dds_LatchRequest& q);
const char* RuleEventProblem(const SampleLimits& limits, const flotilla_dds_RuleEvent& e);
// Virtual time: a process's report, in a swarm of `hosts` processes.
const char* TimeReportProblem(int hosts, const flotilla_dds_TimeReport& r);
// A link message for the world's relay.
const char* RelayProblem(const SampleLimits& limits, const flotilla_dds_LinkMessage& m);

// A checked sample decoded as the controller and the recorder take it.
Message MessageOf(const flotilla_dds_LinkMessage& s);
Effects::Applied AppliedOf(const flotilla_dds_RuleEvent& e);

}  // namespace flotilla::agent
