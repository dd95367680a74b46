#include "world/micro_options.h"

namespace flotilla::world {

std::string_view NameOf(MicroMode m) {
  switch (m) {
    case MicroMode::kPair: return "pair";
    case MicroMode::kPwEdge: return "pw-edge";
    case MicroMode::kPwSweep: return "pw-sweep";
  }
  return "?";
}

std::optional<MicroMode> ParseMicroMode(std::string_view name) {
  for (MicroMode m : {MicroMode::kPair, MicroMode::kPwEdge, MicroMode::kPwSweep}) {
    if (NameOf(m) == name) return m;
  }
  return std::nullopt;
}

std::string_view NameOf(MicroSampler s) { return s == MicroSampler::kEvents ? "events" : "steps"; }

std::optional<MicroSampler> ParseMicroSampler(std::string_view name) {
  for (MicroSampler s : {MicroSampler::kSteps, MicroSampler::kEvents}) {
    if (NameOf(s) == name) return s;
  }
  return std::nullopt;
}

}  // namespace flotilla::world
