// The exit codes of every flotilla command.
#pragma once

#include "synth/status.h"

namespace flotilla::deploy {

enum ExitCode : int {
  kExitDone = 0,       // the command did what was asked, and it held
  kExitRunFailed = 1,  // it ran, and the run failed (a check or verification did not hold)
  kExitBadInput = 2,   // bad input or usage: nothing was run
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
