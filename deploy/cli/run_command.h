// `flotilla run`: a scenario as a swarm of processes (deploy/launch/run_once.h),
// or, with --runs or --sweep, a study of such runs (deploy/study/run_study.h).
// Its flags are declared here; `flotilla run --help` and docs/cli.md list them.
#pragma once

#include <CLI/CLI.hpp>

#include <ostream>

#include "deploy/launch/run_args.h"

namespace flotilla::deploy {

CLI::App* AddRunCommand(CLI::App& app, RunArgs& args);
// One run, or a study; its exit code (deploy/io/exit_code.h).
int RunRun(const RunArgs& args, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
