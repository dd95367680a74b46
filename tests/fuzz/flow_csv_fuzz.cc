// Flow fields as CSV (`flotilla flow show`, a scenario's tank flow) and the
// field they make, sampled across the tank.
#include "deploy/io/flow_io.h"
#include "tests/fuzz/fuzz_files.h"

using namespace flotilla;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto f = deploy::ParseFlowCsv("fuzz.csv", fuzz::AsString(data, size));
  if (!f.ok()) return 0;
  for (double x = -1.5; x <= 1.5; x += 0.25) {
    for (double y = -1.5; y <= 1.5; y += 0.25) f->At(x, y);
  }
  f->MeanSpeed(0.5);
  return 0;
}
