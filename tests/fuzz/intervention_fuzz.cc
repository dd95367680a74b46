// A live intervention's bytes: what a run control carries to the world
// (an Intervention, resolved) and what the world's flotilla_intervention
// carries to agents and monitors (an AppliedIntervention). Whoever holds the
// run's key, or forges a sample, chooses them.
#include "deploy/io/schedule_io.h"
#include "tests/fuzz/fuzz_files.h"

using namespace flotilla;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > deploy::kMaxInterventionBytes) return 0;
  agent::LinkOptions base;
  base.delay.a = 0.5;
  pb::Intervention p;
  if (p.ParseFromArray(data, static_cast<int>(size))) {
    auto x = deploy::InterventionFromProto(p, "fuzz", 24, base, deploy::ScheduleForm::kResolved);
    if (x.ok()) {
      // What the world writes back reads as what it took.
      auto again = deploy::InterventionFromProto(deploy::InterventionToProto(*x), "fuzz again", 24, base,
                                                 deploy::ScheduleForm::kResolved);
      FUZZ_ASSERT(again.ok() && again->Describe() == x->Describe());
      const agent::LinkSchedule s(base, {*x});
      FUZZ_ASSERT(s.At(x->at_s, 0, 23).rate_hz >= 0);
    }
  }
  pb::AppliedIntervention a;
  if (a.ParseFromArray(data, static_cast<int>(size))) {
    (void)deploy::InterventionFromProto(a.intervention(), "fuzz applied", 24, {}, deploy::ScheduleForm::kResolved);
  }
  return 0;
}
