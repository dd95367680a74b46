// The state of a well-mixed swarm in the microscopic model (docs/grammar.md
// §6.2): the assemblies (bonds, layouts, yield) plus every module's label, with
// links, unlinks and the instant update closure applied by the rules. Owned
// by one run; not thread-safe. The ruleset and target must outlive it.
#pragma once

#include <cstdint>
#include <vector>

#include "synth/ruleset.h"
#include "synth/status.h"
#include "synth/target.h"
#include "world/assemblies.h"

namespace flotilla::world {

// Counts of what happened (steps and null steps belong to the model).
struct SwarmCounters {
  uint64_t links = 0;              // formation events
  uint64_t unlinks = 0;
  uint64_t updates = 0;            // update rules applied (forward and reverse)
  uint64_t geometry_rejects = 0;   // link rules refused because modules would overlap
  uint64_t wrong_structures = 0;   // components larger than the target, or of its size but another shape
  uint64_t targets_broken = 0;     // unlinks inside a finished target (must stay 0)
};

class SwarmState {
 public:
  // `modules` isolated modules labelled (0,0). With `instant_reverse_updates`
  // false, reverse updates are left out of the update closure (they then
  // fire at encounters, with p_rev: spec 1.6's alternative).
  SwarmState(const synth::Ruleset& rules, const synth::Target& target, int modules,
             bool instant_reverse_updates = true);

  const Assemblies& assemblies() const { return a_; }
  int modules() const { return a_.modules(); }
  int connectors() const { return a_.connectors(); }
  int component(int m) const { return a_.component(m); }
  int partner(int m, int s) const { return a_.partner(m, s); }
  int partner_slot(int m, int s) const { return a_.partner_slot(m, s); }
  int free_slots(int m) const { return a_.free_slots(m); }
  int FreeSlot(int m, int k) const { return a_.FreeSlot(m, k); }
  int yield() const { return a_.yield(); }
  int component_count() const { return a_.component_count(); }
  const std::vector<Assemblies::BondRef>& bonds() const { return a_.bonds(); }
  synth::Label label(int m) const { return label_[m]; }
  synth::RelLabel Rel(int m, int s) const { return synth::Rel(label_[m], s, a_.connectors()); }
  SwarmCounters counters() const;

  // Links (x, cx) to (y, cy) with rule `rule` (x receives rhs[swapped?1:0]),
  // then runs the update closure. Returns false, changing nothing, if the
  // components would overlap (geometry rejection).
  [[nodiscard]] StatusOr<bool> Link(int x, int cx, int y, int cy, uint32_t rule, bool swapped);
  // Unlinks the bond at (x, cx) with unlink rule `rule`, then runs the
  // update closure on both parts.
  [[nodiscard]] Status Unlink(int x, int cx, uint32_t rule, bool swapped);
  // Applies update rule `rule` on the bond at (x, cx), then the closure.
  [[nodiscard]] Status Update(int x, int cx, uint32_t rule, bool swapped);

 private:
  Status Closure(std::vector<int> work);
  void Write(int m, int s, synth::RelLabel g) { label_[m] = synth::WriteBack(g, s, a_.connectors()); }

  const synth::Ruleset& rules_;
  const bool instant_reverse_;
  Assemblies a_;
  std::vector<synth::Label> label_;
  SwarmCounters counters_;
};

}  // namespace flotilla::world
