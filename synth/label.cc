#include "synth/label.h"

namespace flotilla::synth {

std::string ToString(RelLabel l, int connectors) {
  if (connectors == kAbstract) return std::to_string(l.a);
  return "(" + std::to_string(l.a) + "," + std::to_string(l.h) + ")";
}

}  // namespace flotilla::synth
