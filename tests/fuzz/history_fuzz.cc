// History files (binary idl/flotilla.proto HistoryFile) as `flotilla check`
// reads and checks them.
#include "deploy/io/history_io.h"
#include "tests/fuzz/fuzz_files.h"
#include "world/history.h"

using namespace flotilla;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto h = deploy::ParseHistoryFile("fuzz.pb", fuzz::AsString(data, size));
  if (!h.ok()) return 0;
  for (const deploy::HistoryRun& r : h->runs) world::CheckHistory(r.history, h->ruleset.ruleset, 10.0);
  return 0;
}
