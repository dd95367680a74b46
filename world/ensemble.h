// Many independent runs of the microscopic model spread over threads. Run i
// always uses the random stream (seed, i), so the results are the same for
// any number of threads.
#pragma once

#include <atomic>
#include <functional>
#include <vector>

#include "world/microscopic.h"

namespace flotilla::world {

struct EnsembleOptions {
  int runs = 100;
  int threads = 0;     // 0: every core
  uint64_t seed = 1;
};

struct Ensemble {
  std::vector<RunResult> runs;  // the completed runs, in run order
  int requested = 0;
  bool interrupted = false;     // stopped early; `runs` holds what finished
};

// Called from the calling thread about ten times a second: (runs done, total).
using Progress = std::function<void(int, int)>;

Ensemble RunEnsemble(const synth::Ruleset& rules, const synth::Target& target, const MicroOptions& micro,
                     const EnsembleOptions& options, const std::atomic<bool>* stop = nullptr,
                     const Progress& progress = {});

// The same for any kind of run: `run(i)` must be a pure function of i (and
// may watch `stop`).
using RunFunction = std::function<RunResult(uint64_t run_index)>;

// The threads RunEnsemble runs side by side (one run each), and the threads
// each of those runs may use within itself (a tank's step), so that a few
// large runs still use every core.
int RunsAtOnce(const EnsembleOptions& options);
int ThreadsPerRun(const EnsembleOptions& options);
Ensemble RunEnsemble(const RunFunction& run, const EnsembleOptions& options, const std::atomic<bool>* stop = nullptr,
                     const Progress& progress = {});

}  // namespace flotilla::world
