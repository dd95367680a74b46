// The run plan (binary idl/flotilla.proto RunPlan): what every process of a
// swarm reads from its run folder, and what observers read off the bus
// (flotilla_run_info), so a stranger may write one.
#include "deploy/io/run_plan.h"
#include "tests/fuzz/fuzz_files.h"

using namespace flotilla;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto plan = deploy::ParseRunPlan(fuzz::AsString(data, size), "fuzz (run plan)");
  if (!plan.ok()) return 0;
  FUZZ_ASSERT(plan->hosts() >= 1);
  return 0;
}
