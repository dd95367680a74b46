// The front door of synthesis: a target and options in, a ruleset with what
// is known of how it builds the target out (docs/grammar.md §2-3).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "synth/label.h"
#include "synth/ruleset.h"
#include "synth/schedule.h"
#include "synth/status.h"
#include "synth/target.h"

namespace flotilla::synth {

enum class Algorithm { kSingleton, kLinchpin, kGs, kRgs };
std::string_view NameOf(Algorithm a);
std::optional<Algorithm> ParseAlgorithm(std::string_view name);

struct SynthOptions {
  Algorithm algorithm = Algorithm::kRgs;
  int smax = 2;                // S_max >= 1; GS and RGS only
  int root = 0;                // the GS root vertex
  std::vector<int> flip;       // RGS: vertices whose block takes the other congruence
  bool record_trace = false;   // keep the state after every event (for invariant checks)
};

// One link event of the build with the state of its sub-assembly after the
// event and all of its update propagation.
struct TraceEvent {
  int edge = -1;                 // the event's bond (target edge)
  bool final = false;            // the finishing rule
  int own_unlink = -1;           // index of the event's own unlink rule, -1 if none
  std::vector<int> vertices;     // the affected sub-assembly
  std::vector<Label> labels;     // labels of every target vertex after the event
  std::vector<char> present;     // present[e]: edge e is bonded after the event
};

// One event of the build plan with its concurrent step (level) and how far
// its update propagation reached (hops of the longest update chain).
struct PlannedEvent {
  int edge = -1;
  int level = 0;
  bool final = false;
  int propagation_depth = 0;
};

struct Synthesis {
  SynthOptions options;
  Ruleset ruleset;
  std::vector<Label> final_labels;  // the finished target's labels, by vertex
  std::vector<PlannedEvent> plan;   // link events in build order
  int schedule_steps = 0;           // the level of the last event (= FINAL join)
  std::vector<TraceEvent> trace;    // filled if options.record_trace
};

// Checks the options against the target (S_max >= 1, root and flip vertices
// exist, flip only for RGS) and synthesizes. Pure function of its inputs.
StatusOr<Synthesis> Synthesize(const Target& t, const SynthOptions& options);

// The individual algorithms, for callers that validated their options.
Synthesis SynthesizeSingleton(const Target& t, const SynthOptions& o);
Synthesis SynthesizeLinchpin(const Target& t, const SynthOptions& o);
Synthesis SynthesizeGs(const Target& t, const SynthOptions& o);
Synthesis SynthesizeRgs(const Target& t, const SynthOptions& o);

}  // namespace flotilla::synth
