#include "world/update_due.h"

namespace flotilla::world {

bool UpdateDue(const synth::Ruleset& rules, const Assemblies& as, int m,
               const std::function<synth::Label(int)>& label_of) {
  const int n = rules.connectors();
  for (int v : as.members(as.component(m))) {
    for (int s = 1; s <= n; ++s) {
      const int p = as.partner(v, s);
      if (p < v) continue;  // each bond once (and -1: none)
      if (!rules.Find(synth::RuleKind::kUpdate, synth::Rel(label_of(v), s, n),
                      synth::Rel(label_of(p), as.partner_slot(v, s), n))
               .empty()) {
        return true;
      }
    }
  }
  return false;
}

}  // namespace flotilla::world
