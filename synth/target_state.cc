#include "synth/target_state.h"

namespace flotilla::synth {

std::vector<int> TargetState::Component(int v) const {
  std::vector<int> out{v};
  std::vector<char> seen(label.size(), 0);
  seen[v] = 1;
  for (size_t i = 0; i < out.size(); ++i) {
    for (const Neighbor& nb : t->neighbors(out[i])) {
      if (present[nb.edge] && !seen[nb.v]) {
        seen[nb.v] = 1;
        out.push_back(nb.v);
      }
    }
  }
  return out;
}

}  // namespace flotilla::synth
