// What `flotilla synth` prints: the ruleset in the paper's notation with its
// analysis, or the same as JSON (a stable interface, documented in docs/formats.md).
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "synth/analysis.h"
#include "synth/synthesis.h"
#include "synth/target.h"
#include "synth/verify.h"

namespace flotilla::deploy {

// Everything known of one ruleset for one target.
struct SynthReport {
  const synth::Target* target = nullptr;
  std::string algorithm;            // as named by the user or the file
  int smax = 0;
  int modules = 24;                 // swarm size for the maximum yield
  const synth::Ruleset* ruleset = nullptr;
  std::optional<synth::Analysis> analysis;           // when synthesized here
  std::vector<synth::Label> final_labels;            // when synthesized here
  std::vector<synth::PlannedEvent> plan;             // when synthesized here
  std::optional<std::vector<std::string>> invariants;  // --check
  std::optional<synth::VerifyReport> verify;           // --verify
  double verify_seconds = 0;
};

std::string PaperText(const SynthReport& r);
nlohmann::json Json(const SynthReport& r);

}  // namespace flotilla::deploy
