// Tracked globe trajectories as CSV (`flotilla flow from-trajectory` and
// `calibrate`), and the field and step statistics made from them.
#include "deploy/io/track_io.h"
#include "tests/fuzz/fuzz_files.h"
#include "world/globe_track.h"

using namespace flotilla;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto track = deploy::ParseTrackCsv("fuzz.csv", fuzz::AsString(data, size));
  if (!track.ok()) return 0;
  world::Steps(*track);
  world::FlowFromTrack(*track, world::GlobeModel{}, 0.5, 16);
  return 0;
}
