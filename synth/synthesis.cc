#include "synth/synthesis.h"

#include <algorithm>

namespace flotilla::synth {

std::string_view NameOf(Algorithm a) {
  switch (a) {
    case Algorithm::kSingleton: return "singleton";
    case Algorithm::kLinchpin: return "linchpin";
    case Algorithm::kGs: return "gs";
    case Algorithm::kRgs: return "rgs";
  }
  return "?";
}

std::optional<Algorithm> ParseAlgorithm(std::string_view name) {
  for (Algorithm a : {Algorithm::kSingleton, Algorithm::kLinchpin, Algorithm::kGs, Algorithm::kRgs}) {
    if (NameOf(a) == name) return a;
  }
  return std::nullopt;
}

StatusOr<Synthesis> Synthesize(const Target& t, const SynthOptions& o) {
  if (o.smax < 1) {
    return Status::InvalidArgument("S_max is " + std::to_string(o.smax) + "; it must be >= 1");
  }
  if (o.root < 0 || o.root >= t.size()) {
    return Status::InvalidArgument("root " + std::to_string(o.root) + " is not a module of the target (0.." +
                                   std::to_string(t.size() - 1) + ")");
  }
  for (int v : o.flip) {
    if (o.algorithm != Algorithm::kRgs) {
      return Status::InvalidArgument("flip applies to rgs only");
    }
    if (v < 0 || v >= t.size()) {
      return Status::InvalidArgument("flip vertex " + std::to_string(v) + " is not a module of the target (0.." +
                                     std::to_string(t.size() - 1) + ")");
    }
  }
  switch (o.algorithm) {
    case Algorithm::kSingleton: return SynthesizeSingleton(t, o);
    case Algorithm::kLinchpin: return SynthesizeLinchpin(t, o);
    case Algorithm::kGs: return SynthesizeGs(t, o);
    case Algorithm::kRgs: return SynthesizeRgs(t, o);
  }
  return Status::Internal("unknown algorithm");
}

}  // namespace flotilla::synth
