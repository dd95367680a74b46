#include "deploy/study/sweep.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

namespace flotilla::deploy {

namespace {

// The shortest text that reads back as exactly v.
std::string Exact(double v) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, end) : std::to_string(v);
}

// Every key a sweep may take, once: what it sets and what it must be.
struct SweepKey {
  const char* name;
  bool probability;  // in [0, 1]; otherwise >= 0, and > 0 where `positive`
  bool positive;
  void (*set)(double v, SimOverrides& o);
};

constexpr SweepKey kKeys[] = {
    {"link.delay", false, false, [](double v, SimOverrides& o) { o.link_delay = "const:" + Exact(v); }},
    {"link.loss", true, false, [](double v, SimOverrides& o) { o.loss = v; }},
    {"link.duplication", true, false, [](double v, SimOverrides& o) { o.duplication = v; }},
    {"link.reordering", true, false, [](double v, SimOverrides& o) { o.reordering = v; }},
    {"link.rate", false, false, [](double v, SimOverrides& o) { o.link_rate_hz = v; }},
    {"encounter_rate", false, true, [](double v, SimOverrides& o) { o.encounter_rate_hz = v; }},
};

const SweepKey* KeyNamed(const std::string& name) {
  for (const SweepKey& k : kKeys) {
    if (name == k.name) return &k;
  }
  return nullptr;
}

// "intervention.N.at_s": the time of the schedule's intervention N (as
// written, from 0); -1 for any other key.
int InterventionIndex(const std::string& key) {
  constexpr std::string_view kPrefix = "intervention.", kSuffix = ".at_s";
  if (key.size() <= kPrefix.size() + kSuffix.size() || key.compare(0, kPrefix.size(), kPrefix) != 0 ||
      key.compare(key.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0) {
    return -1;
  }
  const char* first = key.data() + kPrefix.size();
  const char* last = key.data() + key.size() - kSuffix.size();
  int n = -1;
  const auto [end, ec] = std::from_chars(first, last, n);
  return ec == std::errc() && end == last && n < 1'000'000 ? n : -1;
}

}  // namespace

std::string SweepKeys() {
  std::string out;
  for (const SweepKey& k : kKeys) out += std::string(out.empty() ? "" : ", ") + k.name;
  return out + ", intervention.N.at_s";
}

StatusOr<Sweep> ParseSweep(const std::string& text) {
  const size_t eq = text.find('=');
  const auto bad = [&](const std::string& what) {
    return Status::InvalidArgument("--sweep \"" + text + "\": " + what);
  };
  if (eq == std::string::npos) return bad("expected KEY=V1,V2,...");
  Sweep sw{text.substr(0, eq), {}};
  if (!KeyNamed(sw.key) && InterventionIndex(sw.key) < 0) return bad("unknown key \"" + sw.key + "\" (" + SweepKeys() + ")");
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

Status ApplySweep(const Sweep& sw, double v, SimOverrides& o) {
  if (const int n = InterventionIndex(sw.key); n >= 0) {
    o.intervention_at_s[n] = v;  // checked against the schedule as the scenario loads
    return Status::Ok();
  }
  const SweepKey* k = KeyNamed(sw.key);
  if (!k) return Status::InvalidArgument("--sweep: unknown key \"" + sw.key + "\" (" + SweepKeys() + ")");
  if (k->probability && v > 1) return Status::InvalidArgument("--sweep: a probability must lie in [0, 1]");
  if (k->positive && v <= 0) return Status::InvalidArgument("--sweep: " + sw.key + " must be > 0");
  k->set(v, o);
  return Status::Ok();
}

}  // namespace flotilla::deploy
