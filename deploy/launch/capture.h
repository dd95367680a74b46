// A short command run to its end for what it prints: a scheduler's client
// (sbatch, squeue) asked one thing. Its standard input is /dev/null; it is
// found on PATH as a shell would find it.
#pragma once

#include <string>
#include <vector>

#include "synth/status.h"

namespace flotilla::deploy {

struct Captured {
  int code = -1;       // its exit code; -1 when killed by a signal
  std::string out;     // its standard output
  std::string err;     // its standard error
};

// Runs `argv` (argv[0] a program name or path); an error only when it
// could not be started at all (not found, no permission), naming it.
StatusOr<Captured> Capture(const std::vector<std::string>& argv);

}  // namespace flotilla::deploy
