#include "agent/link_model.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace flotilla::agent {

double DelaySpec::Draw(Rng& rng) const {
  double d = a;
  switch (kind) {
    case Kind::kConstant: break;
    case Kind::kUniform: d = a + (b - a) * rng.Uniform(); break;
    case Kind::kNormal: d = a + b * rng.Gaussian(); break;
    case Kind::kExponential: d = -a * std::log(1.0 - rng.Uniform()); break;
    case Kind::kSamples: d = samples[rng.Below(static_cast<uint32_t>(samples.size()))]; break;
  }
  return std::max(0.0, d);
}

double DelaySpec::Mean() const {
  switch (kind) {
    case Kind::kUniform: return (a + b) / 2;
    case Kind::kSamples: {
      double s = 0;
      for (double v : samples) s += v;
      return samples.empty() ? 0 : s / static_cast<double>(samples.size());
    }
    default: return a;
  }
}

StatusOr<DelaySpec> ParseDelay(const std::string& text) {
  auto bad = [&](const std::string& what) {
    return Status::InvalidArgument("delay \"" + text + "\": " + what +
                                   " (const:S, uniform:LO,HI, normal:MEAN,SD, exp:MEAN or samples:FILE)");
  };
  DelaySpec d;
  const size_t colon = text.find(':');
  const std::string kind = colon == std::string::npos ? "const" : text.substr(0, colon);
  const std::string args = colon == std::string::npos ? text : text.substr(colon + 1);
  if (kind == "samples") {
    std::ifstream in(args);
    if (!in) return Status::NotFound(args + ": cannot open the delay samples");
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      line = line.substr(0, line.find('#'));
      std::istringstream ls(line);
      double v;
      if (!(ls >> v)) {
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        return Status::InvalidArgument(args + ":" + std::to_string(n) + ": not a delay in seconds: \"" + line + "\"");
      }
      if (v < 0) return Status::InvalidArgument(args + ":" + std::to_string(n) + ": a delay cannot be negative");
      d.samples.push_back(v);
    }
    if (d.samples.empty()) return Status::InvalidArgument(args + ": no delay samples in the file");
    d.kind = DelaySpec::Kind::kSamples;
    return d;
  }
  std::vector<double> v;
  std::istringstream ss(args);
  for (std::string part; std::getline(ss, part, ',');) {
    try {
      size_t used = 0;
      v.push_back(std::stod(part, &used));
      if (used != part.size()) return bad("\"" + part + "\" is not a number");
    } catch (const std::exception&) {
      return bad("\"" + part + "\" is not a number");
    }
  }
  auto need = [&](size_t n) { return v.size() == n; };
  if (kind == "const" && need(1)) {
    d = {DelaySpec::Kind::kConstant, v[0], 0, {}};
  } else if (kind == "uniform" && need(2)) {
    d = {DelaySpec::Kind::kUniform, v[0], v[1], {}};
  } else if (kind == "normal" && need(2)) {
    d = {DelaySpec::Kind::kNormal, v[0], v[1], {}};
  } else if (kind == "exp" && need(1)) {
    d = {DelaySpec::Kind::kExponential, v[0], 0, {}};
  } else {
    return bad("unknown form");
  }
  if (Status st = CheckDelay(d); !st.ok()) return bad(st.message());
  return d;
}

Status CheckDelay(const DelaySpec& d) {
  auto bad = [](const std::string& what) { return Status::InvalidArgument(what); };
  if (!std::isfinite(d.a) || !std::isfinite(d.b)) return bad("a delay is a finite number of seconds");
  switch (d.kind) {
    case DelaySpec::Kind::kConstant:
    case DelaySpec::Kind::kExponential:
      if (d.a < 0) return bad("a delay cannot be negative");
      return Status::Ok();
    case DelaySpec::Kind::kUniform:
      if (d.a < 0) return bad("a delay cannot be negative");
      if (d.b < d.a) return bad("high below low");
      return Status::Ok();
    case DelaySpec::Kind::kNormal:
      if (d.a < 0) return bad("a delay cannot be negative");
      if (d.b < 0) return bad("negative standard deviation");
      return Status::Ok();
    case DelaySpec::Kind::kSamples:
      if (d.samples.empty()) return bad("no delay samples");
      for (double v : d.samples) {
        if (!std::isfinite(v)) return bad("a delay is a finite number of seconds");
        if (v < 0) return bad("a delay cannot be negative");
      }
      return Status::Ok();
  }
  return bad("not a kind of delay");
}

std::vector<double> LinkDirection::Send(double now, const LinkOptions& o, Rng& rng) {
  std::vector<double> out;
  double depart = now;
  if (o.rate_hz > 0) {  // queue behind the messages already waiting to go
    depart = std::max(now, next_free_);
    next_free_ = depart + 1.0 / o.rate_hz;
  }
  if (rng.Bernoulli(o.loss)) return out;
  const int copies = rng.Bernoulli(o.duplication) ? 2 : 1;
  for (int i = 0; i < copies; ++i) {
    double t = depart + o.delay.Draw(rng);
    if (rng.Bernoulli(o.reordering)) t += o.delay.Draw(rng) + 1e-9;  // overtaken by later messages
    out.push_back(t);
  }
  return out;
}

}  // namespace flotilla::agent
