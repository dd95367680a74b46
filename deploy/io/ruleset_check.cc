#include "deploy/io/ruleset_check.h"

#include "synth/verify.h"

namespace flotilla::deploy {

namespace {

constexpr size_t kVerifyStates = 20000;  // a quick look, not a proof (flotilla synth --verify)

}  // namespace

std::vector<std::string> RulesetWarnings(const synth::Ruleset& rs, const synth::Target& t, const std::string& where) {
  std::vector<std::string> warnings;
  synth::VerifyOptions vo;
  vo.modules = t.size();
  vo.max_states = kVerifyStates;
  auto v = synth::Verify(rs, t, vo);
  if (!v.ok()) {
    warnings.push_back(where + ": not verified (" + v.status().message() + ")");
  } else if (v->deadlocked_states > 0) {
    warnings.push_back(where + ": " + std::to_string(t.size()) + " modules can end where the target is out of reach (" +
                       std::to_string(v->deadlocked_states) + " of " + std::to_string(v->states) +
                       " states explored, e.g. " + v->example_deadlock +
                       "): a run may never reach its yield (flotilla synth --ruleset FILE --verify tells more)");
  } else if (!v->stable_wrong.empty()) {
    warnings.push_back(where + ": wrong structures are stable, e.g. " + v->stable_wrong.front());
  }
  return warnings;
}

}  // namespace flotilla::deploy
