#include "deploy/launch/run_pace.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace flotilla::deploy::launch {

namespace {

// Three significant digits, but a whole number from 1,000 on ("3012", not
// "3.01e+03").
std::string Rate(double v) {
  char out[32];
  std::snprintf(out, sizeof out, v >= 1000 ? "%.0f" : "%.3g", v);
  return out;
}

}  // namespace

void RunPace::Note(double wall_s, double sim_s, uint64_t encounters, uint32_t yield, uint32_t target) {
  if (!seen_.empty() && sim_s < seen_.back().sim_s) seen_.clear();  // a new run's clock
  seen_.push_back({wall_s, sim_s, encounters});
  while (seen_.size() > 2 && wall_s - seen_[1].wall_s >= kWindowS) seen_.pop_front();
  yield_ = yield;
  target_ = target;
}

std::string RunPace::Text() const {
  if (seen_.size() < 2 || seen_.back().wall_s - seen_.front().wall_s < 1) return "";
  const Seen& a = seen_.front();
  const Seen& b = seen_.back();
  const double wall = b.wall_s - a.wall_s;
  const double sim_rate = (b.sim_s - a.sim_s) / wall;
  const double enc_rate = static_cast<double>(b.encounters - std::min(a.encounters, b.encounters)) / wall;
  const std::string pace = "  " + Rate(sim_rate) + " s/s  " + Rate(enc_rate) + " encounters/s";
  // The earliest end the limits give.
  double eta = std::numeric_limits<double>::infinity();
  const char* why = "";
  auto consider = [&](double s, const char* cause) {
    if (s >= 0 && s < eta) eta = s, why = cause;
  };
  if (limits_.wall_limit_s > 0) consider(limits_.wall_limit_s - b.wall_s, "wall limit");
  if (sim_rate > 0 && limits_.time_limit_s > 0) consider((limits_.time_limit_s - b.sim_s) / sim_rate, "time limit");
  const bool by_yield = sim_rate > 0 && target_ > 0 && yield_ > 0 && yield_ < target_;
  if (by_yield) {
    // The yield so far, as if it kept its pace: assembly slows as free
    // modules run out, so this is a lower bound, said as an estimate.
    const double sim_needed = b.sim_s * (static_cast<double>(target_) / yield_ - 1);
    consider(sim_needed / sim_rate, "target yield, at its pace so far");
  }
  if (!std::isfinite(eta)) return pace;
  return pace + "  ends in about " + HumanDuration(eta) + " (" + why + ")";
}

std::string HumanDuration(double s) {
  char out[32];
  if (s < 90) {
    std::snprintf(out, sizeof out, "%.0f s", std::max(0.0, s));
  } else if (s < 5400) {
    std::snprintf(out, sizeof out, "%.0f min", s / 60);
  } else {
    std::snprintf(out, sizeof out, "%.1f h", s / 3600);
  }
  return out;
}

}  // namespace flotilla::deploy::launch
