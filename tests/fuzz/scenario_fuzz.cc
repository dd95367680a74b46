// Scenario files (idl/flotilla.proto Scenario) as `flotilla sim` and `run`
// load them, with every field checked; the file sits in a folder beside the
// shipped targets and rulesets, so that its references resolve as a user's.
#include <unistd.h>

#include <filesystem>

#include "deploy/io/scenario_io.h"
#include "tests/fuzz/fuzz_files.h"

using namespace flotilla;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::filesystem::path dir(fuzz::ScratchDir());
  for (const char* d : {"targets", "rulesets"}) {
    std::error_code ec;
    std::filesystem::create_directory_symlink(fuzz::SourcePath(std::string("deploy/") + d), dir / d, ec);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::WriteInput(data, size, "scenarios/fuzz.textproto");
  deploy::SimOverrides none;
  auto setup = deploy::LoadSimSetup(path, none);
  (void)setup;
  return 0;
}
