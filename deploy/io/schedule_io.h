// Interventions as files and plans carry them (idl/flotilla.proto
// Intervention): a scenario's schedule or a schedule file resolved into
// agent::Intervention, checked with the position of every bad value, and
// back into the resolved form a run plan, a history and the bus carry.
#pragma once

#include <google/protobuf/repeated_ptr_field.h>

#include <string>
#include <vector>

#include "agent/intervention.h"
#include "deploy/io/textproto.h"
#include "flotilla.pb.h"
#include "synth/status.h"

namespace flotilla::deploy {

// The most an intervention's bytes on the bus may be (a delay's samples,
// about 100,000 at most).
inline constexpr size_t kMaxInterventionBytes = size_t{1} << 20;

// How the list is written: by a person (a scenario or schedule file: the
// delay as text, fields left out are the base link's), or resolved (a run
// plan: every link field set, the delay typed).
enum class ScheduleForm { kWritten, kResolved };

// The interventions of `list` (the field "intervention" of the message
// `map` locates), for a swarm of `modules` whose link is `base`; in time
// order (one time keeps the written order).
StatusOr<std::vector<agent::Intervention>> InterventionsFromProto(
    const google::protobuf::RepeatedPtrField<pb::Intervention>& list, const SourceMap& map, int modules,
    const agent::LinkOptions& base, ScheduleForm form);

// One intervention; `where` names it in errors.
StatusOr<agent::Intervention> InterventionFromProto(const pb::Intervention& p, const std::string& where, int modules,
                                                    const agent::LinkOptions& base, ScheduleForm form);

// A schedule file (`flotilla run --schedule FILE`, pb::Schedule).
StatusOr<std::vector<agent::Intervention>> LoadSchedule(const std::string& path, int modules,
                                                        const agent::LinkOptions& base);

// The resolved form.
pb::Intervention InterventionToProto(const agent::Intervention& x);

pb::DelayModel DelayToProto(const agent::DelaySpec& d);
// A typed delay, checked as a delay the scenario gave would be.
StatusOr<agent::DelaySpec> DelayFromProto(const pb::DelayModel& m);

}  // namespace flotilla::deploy
