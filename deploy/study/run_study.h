// `flotilla run --runs N [--sweep KEY=V1,V2,...]`: a study of process
// swarms. Each run has its own processes and run folder, one after another
// or side by side (--jobs, deploy/study/side_by_side.h), under one study folder (`--out`, default runs/<name>-study-<time>):
// value-K/run-J (run-J without a sweep), run J seeded with the scenario's
// seed + J. The study's summary takes the shapes of `flotilla sim --sweep`:
// study.csv (a row per value), study.svg (final yield and time to the
// maximum yield against the value) and study.json, every run's figures
// read back from its summary.json.
#pragma once

#include <ostream>

#include "deploy/launch/run_args.h"
#include "deploy/io/scenario_io.h"

namespace flotilla::deploy {

// Whether the command asks for more than one run (--runs, the scenario's
// runs, or --sweep).
bool IsStudy(const RunArgs& a, const SimSetup& s);

// Runs the study; its exit code: 0 when every run reached its target yield,
// 3 when interrupted (Ctrl-C ends the run going and the study), otherwise
// that of the first run that did not.
int RunStudy(const RunArgs& a, const SimSetup& s, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
