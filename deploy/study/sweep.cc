#include "deploy/study/sweep.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace flotilla::deploy {

StatusOr<Sweep> ParseSweep(const std::string& text) {
  const size_t eq = text.find('=');
  const auto bad = [&](const std::string& what) {
    return Status::InvalidArgument("--sweep \"" + text + "\": " + what);
  };
  if (eq == std::string::npos) return bad("expected KEY=V1,V2,...");
  Sweep sw{text.substr(0, eq), {}};
  static const char* kKeys[] = {"link.delay", "link.loss", "link.duplication", "link.reordering", "link.rate",
                                "encounter_rate"};
  if (std::find(std::begin(kKeys), std::end(kKeys), sw.key) == std::end(kKeys)) {
    return bad("unknown key \"" + sw.key +
               "\" (link.delay, link.loss, link.duplication, link.reordering, link.rate, encounter_rate)");
  }
  std::stringstream ss(text.substr(eq + 1));
  for (std::string v; std::getline(ss, v, ',');) {
    try {
      size_t used = 0;
      sw.values.push_back(std::stod(v, &used));
      if (used != v.size()) return bad("\"" + v + "\" is not a number");
    } catch (const std::exception&) {
      return bad("\"" + v + "\" is not a number");
    }
    if (!std::isfinite(sw.values.back()) || sw.values.back() < 0) return bad("values must be finite numbers >= 0");
  }
  if (sw.values.empty()) return bad("no values");
  return sw;
}

Status ApplySweep(const Sweep& sw, double v, SimSetup& s) {
  world::AgentOptions& a = s.agent;
  if (sw.key == "link.delay") {
    a.link.delay = {agent::DelaySpec::Kind::kConstant, v, 0, {}};
  } else if (sw.key == "link.loss") {
    a.link.loss = v;
  } else if (sw.key == "link.duplication") {
    a.link.duplication = v;
  } else if (sw.key == "link.reordering") {
    a.link.reordering = v;
  } else if (sw.key == "link.rate") {
    a.link.rate_hz = v;
  } else if (sw.key == "encounter_rate") {
    if (v <= 0) return Status::InvalidArgument("--sweep: encounter_rate must be > 0");
    a.encounter_rate_hz = v;
  }
  if ((sw.key == "link.loss" || sw.key == "link.duplication" || sw.key == "link.reordering") && v > 1) {
    return Status::InvalidArgument("--sweep: a probability must lie in [0, 1]");
  }
  return Status::Ok();
}

Status ApplySweep(const Sweep& sw, double v, SimOverrides& o) {
  if ((sw.key == "link.loss" || sw.key == "link.duplication" || sw.key == "link.reordering") && v > 1) {
    return Status::InvalidArgument("--sweep: a probability must lie in [0, 1]");
  }
  if (sw.key == "link.delay") {
    o.link_delay = "const:" + std::to_string(v);
  } else if (sw.key == "link.loss") {
    o.loss = v;
  } else if (sw.key == "link.duplication") {
    o.duplication = v;
  } else if (sw.key == "link.reordering") {
    o.reordering = v;
  } else if (sw.key == "link.rate") {
    o.link_rate_hz = v;
  } else if (sw.key == "encounter_rate") {
    if (v <= 0) return Status::InvalidArgument("--sweep: encounter_rate must be > 0");
    o.encounter_rate_hz = v;
  }
  return Status::Ok();
}

}  // namespace flotilla::deploy
