// The bodies of a well-mixed swarm without their labels: which connectors
// are bonded, the sub-assemblies (components) with their rigid layouts, and
// the yield (components shaped like the target), kept up to date as bonds
// form and break. Shared by the microscopic model and the agent-level world.
// Owned by one run; not thread-safe. The target must outlive it.
#pragma once

#include <cstdint>
#include <vector>

#include "synth/shape_id.h"
#include "synth/target.h"

namespace flotilla::world {

class Assemblies {
 public:
  Assemblies(const synth::Target& target, int modules);

  int modules() const { return static_cast<int>(comp_of_.size()); }
  int connectors() const { return n_; }
  int component(int m) const { return comp_of_[m]; }
  // The module bonded to slot s (1..N) of m, or -1; and that module's slot.
  int partner(int m, int s) const { return partner_[m * n_ + s - 1] >= 0 ? partner_[m * n_ + s - 1] / n_ : -1; }
  int partner_slot(int m, int s) const { return partner_[m * n_ + s - 1] % n_ + 1; }
  int free_slots(int m) const { return free_[m]; }
  int FreeSlot(int m, int k) const;  // the k-th (0-based) free slot of m

  int yield() const { return yield_; }
  int component_count() const { return live_components_; }
  int component_size(int c) const { return static_cast<int>(comps_[c].members.size()); }
  bool is_target(int c) const { return comps_[c].is_target; }
  const std::vector<int>& members(int c) const { return comps_[c].members; }
  // Where module m sits in its component's frame (module spacings) and how
  // it is turned (units of pi/N), for drawing a sub-assembly.
  double layout_x(int m) const { return x_[m]; }
  double layout_y(int m) const { return y_[m]; }
  int orientation(int m) const { return orient_[m]; }

  // Every bond once, as (module, slot) of its lower-numbered module.
  struct BondRef {
    int m, s;
  };
  const std::vector<BondRef>& bonds() const { return bonds_; }

  // Whether bonding (x, cx) to (y, cy) would place two modules on one spot.
  // x and y must be in different components, the slots free.
  bool Fits(int x, int cx, int y, int cy) const;
  // Bonds them and merges the components; false (nothing changed) if the
  // components would overlap.
  bool Bond(int x, int cx, int y, int cy);
  // Breaks the bond at (x, cx) and splits the component.
  void Unbond(int x, int cx);

  uint64_t wrong_structures() const { return wrong_structures_; }  // larger than the target, or its size but not its shape
  uint64_t targets_broken() const { return targets_broken_; }      // bonds broken inside a finished target

 private:
  struct Comp {
    std::vector<int> members;
    bool is_target = false;
  };
  // Where `move`'s component lands when (stay, cs) bonds to (move, cm).
  struct Placement {
    int rot;
    std::vector<double> x, y;
  };
  Placement Place(int stay, int cs, int move, int cm) const;
  bool Overlap(int comp, const Placement& p) const;
  void Classify(int c);
  int NewComp();

  const synth::Target& target_;
  const int n_;
  const synth::ShapeId target_id_;
  std::vector<int> partner_;  // m * N + (s-1) -> partner * N + (partner slot - 1), or -1
  std::vector<int> free_;
  std::vector<int> comp_of_;
  std::vector<double> x_, y_;  // layout in the component's frame, in module spacings
  std::vector<int> orient_;    // units of pi/N
  std::vector<Comp> comps_;
  std::vector<int> free_comps_;
  std::vector<BondRef> bonds_;
  std::vector<int> bond_index_;  // m * N + (s-1) -> index in bonds_, or -1
  int yield_ = 0;
  int live_components_ = 0;
  uint64_t wrong_structures_ = 0;
  uint64_t targets_broken_ = 0;
};

}  // namespace flotilla::world
