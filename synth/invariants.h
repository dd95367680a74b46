// The invariants I1-I7 of docs/grammar.md §3.9, checked on a synthesis made with
// record_trace. Each violation is one human-readable line.
#pragma once

#include <string>
#include <vector>

#include "synth/synthesis.h"
#include "synth/target.h"

namespace flotilla::synth {

// I1 after each event only its own unlink applies in its sub-assembly;
// I2 no unlink applies in the finished target; I3 no free slot of the finished
// target shows a label on a link rule's left side; I4 no update applies in the
// finished target; I5 update left sides are pairwise distinct; I6 (RGS) at most
// |E| link rules; I7 label-depth steps equal the schedule's steps.
std::vector<std::string> CheckInvariants(const Target& t, const Synthesis& s);

}  // namespace flotilla::synth
