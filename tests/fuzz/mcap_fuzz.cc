// Recordings (MCAP) as `flotilla replay` and `flotilla check` read them:
// opened through the summary or recovered by a scan, every message visited,
// a span read in log-time order, the run plan and the history rebuilt and
// checked.
#include <limits>

#include "deploy/io/run_plan.h"
#include "monitor/mcap_reader.h"
#include "monitor/recording_history.h"
#include "tests/fuzz/fuzz_files.h"
#include "world/history.h"

using namespace flotilla;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::WriteInput(data, size, "fuzz.mcap");
  auto r = monitor::McapReader::Open(path);
  if (!r.ok()) return 0;
  const monitor::McapReader& reader = **r;
  uint64_t visited = 0, read = 0;
  (void)reader.ForEach([&](const monitor::mcap::Message&) { return ++visited < 100000; });
  (void)reader.Read(0, std::numeric_limits<uint64_t>::max(),
                    [&](const monitor::mcap::Message&) { return ++read < 100000; });
  auto plan = monitor::PlanOfRecording(reader);
  if (!plan.ok()) return 0;
  auto loaded = deploy::CheckRunPlan(*plan, deploy::SourceMap("fuzz.mcap (its run plan)", nullptr, nullptr));
  if (!loaded.ok()) return 0;
  auto h = monitor::HistoryFromRecording(reader, loaded->ruleset.ruleset, loaded->ruleset.target,
                                         static_cast<int>(loaded->proto.modules()), loaded->interventions);
  if (h.ok()) world::CheckHistory(*h, loaded->ruleset.ruleset, 10.0);
  return 0;
}
