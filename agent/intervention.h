// Interventions: changes to a running swarm at given simulated times (the
// link of some robots, robots killed), and the link schedule they make.
// Pure model: the agent adapter asks the schedule which link a hop takes;
// the world adapter kills and records (docs/interventions.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agent/link_model.h"
#include "synth/status.h"

namespace flotilla::agent {

// Robots by id, as ranges: "0-11,14"; empty: every robot.
class RobotSet {
 public:
  // Every robot.
  RobotSet() = default;
  // Parses "A", "A-B" and lists of them; every id below `modules`.
  static StatusOr<RobotSet> Parse(const std::string& text, int modules);

  bool all() const { return ranges_.empty(); }
  bool Has(uint32_t robot) const;
  // Its canonical text: ranges sorted and merged ("" for every robot).
  std::string ToString() const;

 private:
  struct Range {
    uint32_t first, last;  // inclusive
  };
  std::vector<Range> ranges_;  // sorted, disjoint, not adjacent
};

struct Intervention {
  enum class Kind { kLink, kRestoreLink, kKill };
  double at_s = 0;
  Kind kind = Kind::kLink;
  RobotSet robots;
  LinkOptions link;  // kLink: the link its robots' hops take from at_s on

  // "link of robots 0-11: delay const:2", "kill robots 3", for logs and reports.
  std::string Describe() const;
};

// Which link each hop takes over time: the base link, unless an intervention
// at or before the hop's send time names either robot of the hop; then the
// latest such (a later one in the list, at one time).
class LinkSchedule {
 public:
  LinkSchedule() = default;
  LinkSchedule(const LinkOptions& base, const std::vector<Intervention>& schedule);
  const LinkOptions& At(double t, uint32_t from, uint32_t to) const;
  const LinkOptions& base() const { return base_; }
  // One more change, at or after every one it has (a live intervention: its
  // time is when the world carried it out); a kill is no change.
  void Add(const Intervention& x);

 private:
  LinkOptions base_;
  std::vector<Intervention> changes_;  // link and restore, in time order
};

// When `robot` is killed by the schedule: its earliest kill later than
// `after_s` (none: nullopt).
std::optional<double> KillTime(const std::vector<Intervention>& schedule, uint32_t robot, double after_s = -1);

// Puts a schedule in time order (stable: one time keeps the written order).
void SortSchedule(std::vector<Intervention>& schedule);

}  // namespace flotilla::agent
