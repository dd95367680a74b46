#include "agent/intervention.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

namespace flotilla::agent {

namespace {

std::optional<uint32_t> Id(std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  uint32_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

std::string Seconds(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

std::string DelayText(const DelaySpec& d) {
  switch (d.kind) {
    case DelaySpec::Kind::kConstant: return "const:" + Seconds(d.a);
    case DelaySpec::Kind::kUniform: return "uniform:" + Seconds(d.a) + "," + Seconds(d.b);
    case DelaySpec::Kind::kNormal: return "normal:" + Seconds(d.a) + "," + Seconds(d.b);
    case DelaySpec::Kind::kExponential: return "exp:" + Seconds(d.a);
    case DelaySpec::Kind::kSamples: return std::to_string(d.samples.size()) + " samples";
  }
  return "?";
}

}  // namespace

StatusOr<RobotSet> RobotSet::Parse(const std::string& text, int modules) {
  RobotSet set;
  if (text.find_first_not_of(' ') == std::string::npos) return set;
  auto bad = [&](const std::string& what) {
    return Status::InvalidArgument("robots \"" + text + "\": " + what +
                                   " (ids and ranges, as \"0-11,14\", of a swarm of " + std::to_string(modules) + ")");
  };
  std::string_view rest(text);
  while (true) {
    const size_t comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    const size_t dash = item.find('-');
    const std::optional<uint32_t> first = Id(item.substr(0, dash));
    const std::optional<uint32_t> last = dash == std::string_view::npos ? first : Id(item.substr(dash + 1));
    if (!first || !last) return bad("\"" + std::string(item) + "\" is not an id or a range of ids");
    if (*last < *first) return bad("the range \"" + std::string(item) + "\" runs backwards");
    if (*last >= static_cast<uint32_t>(modules)) return bad("robot " + std::to_string(*last) + " is not in the swarm");
    set.ranges_.push_back({*first, *last});
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  std::sort(set.ranges_.begin(), set.ranges_.end(), [](const Range& a, const Range& b) { return a.first < b.first; });
  std::vector<Range> merged;
  for (const Range& r : set.ranges_) {
    if (!merged.empty() && r.first <= merged.back().last + 1) {
      merged.back().last = std::max(merged.back().last, r.last);
    } else {
      merged.push_back(r);
    }
  }
  set.ranges_ = std::move(merged);
  return set;
}

bool RobotSet::Has(uint32_t robot) const {
  if (ranges_.empty()) return true;
  auto it = std::upper_bound(ranges_.begin(), ranges_.end(), robot,
                             [](uint32_t r, const Range& x) { return r < x.first; });
  return it != ranges_.begin() && robot <= std::prev(it)->last;
}

std::string RobotSet::ToString() const {
  std::string s;
  for (const Range& r : ranges_) {
    if (!s.empty()) s += ',';
    s += std::to_string(r.first);
    if (r.last != r.first) s += '-' + std::to_string(r.last);
  }
  return s;
}

std::string Intervention::Describe() const {
  const std::string who = robots.all() ? "every robot" : "robots " + robots.ToString();
  switch (kind) {
    case Kind::kKill: return "kill " + who;
    case Kind::kRestoreLink: return "restore the link of " + who;
    case Kind::kLink: {
      std::string s = "link of " + who + ": delay " + DelayText(link.delay);
      if (link.loss > 0) s += ", loss " + Seconds(link.loss);
      if (link.duplication > 0) s += ", duplication " + Seconds(link.duplication);
      if (link.reordering > 0) s += ", reordering " + Seconds(link.reordering);
      if (link.rate_hz > 0) s += ", rate " + Seconds(link.rate_hz) + " Hz";
      return s;
    }
  }
  return "?";
}

void SortSchedule(std::vector<Intervention>& schedule) {
  std::stable_sort(schedule.begin(), schedule.end(),
                   [](const Intervention& a, const Intervention& b) { return a.at_s < b.at_s; });
}

LinkSchedule::LinkSchedule(const LinkOptions& base, const std::vector<Intervention>& schedule) : base_(base) {
  for (const Intervention& x : schedule) {
    if (x.kind != Intervention::Kind::kKill) changes_.push_back(x);
  }
  SortSchedule(changes_);
}

void LinkSchedule::Add(const Intervention& x) {
  if (x.kind == Intervention::Kind::kKill) return;
  changes_.push_back(x);
  SortSchedule(changes_);  // stable: one later at the same time stays later
}

const LinkOptions& LinkSchedule::At(double t, uint32_t from, uint32_t to) const {
  // Schedules are short (a handful of changes): the latest that applies,
  // looked for from the end.
  for (auto it = changes_.rbegin(); it != changes_.rend(); ++it) {
    if (it->at_s > t || !(it->robots.Has(from) || it->robots.Has(to))) continue;
    return it->kind == Intervention::Kind::kRestoreLink ? base_ : it->link;
  }
  return base_;
}

std::optional<double> KillTime(const std::vector<Intervention>& schedule, uint32_t robot, double after_s) {
  std::optional<double> t;
  for (const Intervention& x : schedule) {
    if (x.kind != Intervention::Kind::kKill || x.at_s <= after_s || !x.robots.Has(robot)) continue;
    if (!t || x.at_s < *t) t = x.at_s;
  }
  return t;
}

}  // namespace flotilla::agent
