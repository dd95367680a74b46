// What a study is before any of it runs: its values, its runs per value,
// its folder, how many run at once, and each run's command line and folder
// (value-K/run-J, or run-J without a sweep; run J seeded with the
// scenario's seed + J), with what an earlier study left there (--resume).
// Run here, side by side (deploy/study/side_by_side.h) or as a Slurm job
// array (deploy/study/slurm_study.h), a run is planned the same way, so the
// three give the same study.
#pragma once

#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "deploy/io/scenario_io.h"
#include "deploy/launch/run_args.h"
#include "deploy/study/study_figures.h"
#include "deploy/study/sweep.h"

namespace flotilla::deploy {

struct StudyPlan {
  Sweep sweep{"", {0}};  // no sweep: one value
  int runs = 1;          // per value
  std::filesystem::path dir;
  std::string ruleset, key;
  int jobs = 1;          // runs at once (--jobs; default DefaultJobs)
  std::string jobs_why;  // what set that number
};

// The study's plan; refused when its folder holds a study already (without
// --resume) or --jobs asks for what the runs cannot share.
StatusOr<StudyPlan> PlanStudy(const RunArgs& a, const SimSetup& s);
// Its folder, made once nothing else stands in the study's way.
Status MakeStudyDir(const StudyPlan& p);
// The plan of a study that exists: its folder is --out, made by PlanStudy
// by the command that planned it (a task of its Slurm job array).
StatusOr<StudyPlan> PlanOfStudy(const RunArgs& a, const SimSetup& s);

// The overrides of value `vi`'s run `j`: the sweep's value and the run's
// seed (the scenario's + j) set, so that each run resolves its setup as a
// single `flotilla run` would.
StatusOr<SimOverrides> OverridesAt(const RunArgs& a, const SimSetup& s, const StudyPlan& p, size_t vi, int j);

// "value = 0.5" (or "all" without a sweep).
std::string ValueText(const StudyPlan& p, size_t vi);

// One run as the study plans it: its command line, its folder, what an
// earlier study left of it.
struct PlannedRun {
  RunArgs args;
  std::filesystem::path dir;
  std::optional<RunFigures> kept;  // it ended before (--resume, or its Slurm task)
  std::string which;               // "  value = 0.5, run 2/10"
  std::string folder;              // "value-0/run-2", under the study folder
  std::string kept_from = "kept from the earlier study";  // what the run's line says of a kept run
};

// What becomes of a run that did not end (cut short, or never started).
enum class Unended {
  kIgnore,  // left as it is (the plain plan: nothing looked at)
  kClear,   // --resume: its folder cleared, to run it again
  kKeep,    // gathering a job array: left for the user to read
};

// The runs of value `vi`; with `look` other than kIgnore, each run's folder
// is read for a run that ended under this plan (its plan.textproto equal
// to the plan this study gives it, run id, domain and observers aside, and
// its summary written by a run not interrupted): that run is kept.
StatusOr<std::vector<PlannedRun>> PlanRuns(const RunArgs& a, const SimSetup& s, const StudyPlan& p, size_t vi,
                                           Unended look);

// "  value = 0.5, run 2/10: exit 0, yield 4, target at 812 s (3 s wall)".
void PrintRun(const PlannedRun& run, int code, const RunFigures& f, std::ostream& out);

}  // namespace flotilla::deploy
