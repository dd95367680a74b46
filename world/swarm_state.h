// The state of a well-mixed swarm (spec-grammar 6.2): every module's label
// and bonds, the rigid layout of every component, and the yield, kept up to
// date as links, unlinks and updates are applied. Owned by one run; not
// thread-safe. The ruleset and target must outlive it.
#pragma once

#include <cstdint>
#include <vector>

#include "synth/ruleset.h"
#include "synth/shape_id.h"
#include "synth/status.h"
#include "synth/target.h"

namespace flotilla::world {

// Counts kept by the state (the steps and null steps belong to the model).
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
  // `modules` isolated modules labelled (0,0). The target gives |V| and the
  // shape that counts for yield.
  SwarmState(const synth::Ruleset& rules, const synth::Target& target, int modules);

  int modules() const { return static_cast<int>(label_.size()); }
  int connectors() const { return n_; }
  synth::Label label(int m) const { return label_[m]; }
  int component(int m) const { return comp_of_[m]; }
  // The module bonded to slot s (1..N) of m, or -1; and that module's slot.
  int partner(int m, int s) const { return partner_[m * n_ + s - 1] >= 0 ? partner_[m * n_ + s - 1] / n_ : -1; }
  int partner_slot(int m, int s) const { return partner_[m * n_ + s - 1] % n_ + 1; }
  int free_slots(int m) const { return free_[m]; }
  // The k-th (0-based) free slot of m.
  int FreeSlot(int m, int k) const;
  synth::RelLabel Rel(int m, int s) const { return synth::Rel(label_[m], s, n_); }

  // Yield: components whose shape is the target's.
  int yield() const { return yield_; }
  int component_count() const { return live_components_; }
  int component_size(int c) const { return static_cast<int>(comps_[c].members.size()); }
  bool is_target(int c) const { return comps_[c].is_target; }
  const std::vector<int>& members(int c) const { return comps_[c].members; }
  const SwarmCounters& counters() const { return counters_; }

  // Links (x, cx) to (y, cy) with rule `rule` (x receives rhs[swapped?1:0]),
  // then runs the update closure. x and y must be in different components
  // and the slots free. Returns false, changing nothing, if the components
  // would overlap (geometry rejection).
  [[nodiscard]] StatusOr<bool> Link(int x, int cx, int y, int cy, uint32_t rule, bool swapped);

  // Unlinks the bond at (x, cx) with unlink rule `rule`, then runs the update
  // closure on both parts.
  [[nodiscard]] Status Unlink(int x, int cx, uint32_t rule, bool swapped);

  // Every bond once, as (module, slot) with module < partner.
  struct BondRef {
    int m, s;
  };
  const std::vector<BondRef>& bonds() const { return bonds_; }

 private:
  struct Comp {
    std::vector<int> members;
    bool is_target = false;
  };

  Status Closure(std::vector<int> work);
  void Write(int m, int s, synth::RelLabel g) { label_[m] = synth::WriteBack(g, s, n_); }
  bool Overlap(int a_comp, const std::vector<double>& bx, const std::vector<double>& by,
               const std::vector<int>& b_members) const;
  void Classify(int c);  // sets is_target and the counters for a new component
  int NewComp();
  void AddBond(int x, int cx, int y, int cy);
  void RemoveBond(int x, int cx);

  const synth::Ruleset& rules_;
  const synth::Target& target_;
  const int n_;
  const synth::ShapeId target_id_;
  std::vector<synth::Label> label_;
  std::vector<int> partner_;  // m * N + (s-1) -> partner * N + (partner slot - 1), or -1
  std::vector<int> free_;
  std::vector<int> comp_of_;
  std::vector<double> x_, y_;  // layout in the component's frame, in module spacings
  std::vector<int> orient_;   // units of pi/N
  std::vector<Comp> comps_;
  std::vector<int> free_comps_;
  std::vector<BondRef> bonds_;
  std::vector<int> bond_index_;  // m * N + (s-1) -> index in bonds_ (for the lower module), or -1
  int yield_ = 0;
  int live_components_ = 0;
  SwarmCounters counters_;
};

}  // namespace flotilla::world
