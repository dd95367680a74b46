// The exit codes of every flotilla command.
#pragma once

#include "synth/status.h"

namespace flotilla::deploy {

enum ExitCode : int {
  kExitDone = 0,       // the command did what was asked, and it held
  kExitRunFailed = 1,  // it ran, and the run failed (a check or verification did not hold)
  kExitBadInput = 2,   // bad input or usage: nothing was run
  // flotilla run and its processes:
  kExitInterrupted = 3,  // stopped by Ctrl-C, SIGTERM or a stop request before the run's condition
  kExitSwarmFailed = 4,  // the swarm never ran: robots not discovered in time, or a process failed to start
  kExitWorldDied = 5,    // the world died mid-run (killed or crashed); the recording and history keep what was
  // The target yield the living robots allowed was reached, but robots were
  // lost on the way, so it was lowered below the run's own: not a full success.
  kExitTargetLowered = 6,
  // The run's results could not be written (its folder's disk full, or made
  // read-only): every file there is whole or absent, never half-written.
  kExitNotWritten = 7,
};

inline int ExitCodeFor(const Status& s) {
  if (s.ok()) return kExitDone;
  switch (s.code()) {
    case Status::Code::kInvalidArgument:
    case Status::Code::kNotFound:
    case Status::Code::kFailedPrecondition:
      return kExitBadInput;
    default:
      return kExitRunFailed;
  }
}

}  // namespace flotilla::deploy
