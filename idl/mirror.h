// The Protobuf mirrors of the DDS topic types (idl/flotilla.proto's
// "recordings" messages), field for field, both ways, in one place: what a
// monitor records and shows, and what a replay publishes. A pure copy:
// what a sample may say is for its reader to check (agent/sample_checks.h,
// monitor/bus_observer.cc). A robot status's peers travel as an array
// (kNoRobot where a connector is not latched) on the bus and as a list of
// the latched connectors in Protobuf.
#pragma once

#include "flotilla.h"
#include "flotilla.pb.h"

namespace flotilla::bus {

void ToProto(const flotilla_dds_RobotStatus& s, pb::RobotStatus* out);
void ToProto(const flotilla_dds_RuleEvent& s, pb::RuleEvent* out);
void ToProto(const flotilla_dds_PoseBlock& s, pb::PoseBlock* out);
void ToProto(const flotilla_dds_WorldStatus& s, pb::WorldStatus* out);
void ToProto(const flotilla_dds_Clock& s, pb::Clock* out);
void ToProto(const flotilla_dds_LatchState& s, pb::LatchState* out);
void ToProto(const flotilla_dds_LinkMessage& s, pb::LinkMessage* out);

// Into a zeroed sample; values too wide for the bus's field are cut to it.
void FromProto(const pb::RobotStatus& p, flotilla_dds_RobotStatus* out);
void FromProto(const pb::RuleEvent& p, flotilla_dds_RuleEvent* out);
void FromProto(const pb::PoseBlock& p, flotilla_dds_PoseBlock* out);
void FromProto(const pb::WorldStatus& p, flotilla_dds_WorldStatus* out);
void FromProto(const pb::Clock& p, flotilla_dds_Clock* out);
void FromProto(const pb::LatchState& p, flotilla_dds_LatchState* out);
void FromProto(const pb::LinkMessage& p, flotilla_dds_LinkMessage* out);

}  // namespace flotilla::bus
