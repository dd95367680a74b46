// A target structure: an acyclic, connected extended graph whose modules have
// N ordered link-slots (or an abstract graph, without slots). Built only
// through Target::Build, which validates it, so every Target is well formed.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "synth/status.h"
#include "synth/structure.h"

namespace flotilla::synth {

// Where a part of a target description came from, for error messages. The
// default names parts by index; the file loader answers "file:line:col".
class SourceLocator {
 public:
  virtual ~SourceLocator() = default;
  virtual std::string Target() const { return "target"; }
  virtual std::string Module(size_t i) const { return "module " + std::to_string(i); }
  virtual std::string Bond(size_t i) const { return "bond " + std::to_string(i); }
};

struct BondSpec {
  int a = 0, b = 0;
  int slot_a = 0, slot_b = 0;  // 0: derive from the cells
};

// A target as written: cells are optional lattice coordinates (N = 4: square
// lattice; N = 6: Eisenstein), from which unset bond slots are derived.
struct TargetSpec {
  std::string name;
  std::optional<int> connectors;
  bool abstract = false;
  std::vector<std::optional<std::pair<int, int>>> cells;  // one per module
  std::vector<BondSpec> bonds;
};

struct Edge {
  int a, b;
  int slot_a, slot_b;  // 0 for abstract targets
};

struct Neighbor {
  int v;       // the neighbouring module
  int edge;    // index into edges()
  int slot;    // this module's slot toward v
  int v_slot;  // v's slot toward this module
};

class Target {
 public:
  // Validates the spec: N >= 2 (or abstract), at least one module, bonds
  // between existing distinct modules, slots within 1..N and used once each,
  // no cycle, connected, no two modules on one cell. Errors name the part.
  static StatusOr<Target> Build(const TargetSpec& spec, const SourceLocator& where = {});

  const std::string& name() const { return name_; }
  int connectors() const { return connectors_; }
  bool abstract() const { return connectors_ == 0; }
  int size() const { return static_cast<int>(neighbors_.size()); }
  const std::vector<Edge>& edges() const { return edges_; }
  // Neighbours of v in ascending vertex index (the synthesis neighbour order).
  const std::vector<Neighbor>& neighbors(int v) const { return neighbors_[v]; }
  // Slot of v on edge e (0 for abstract targets).
  int SlotOf(int v, int e) const { return edges_[e].a == v ? edges_[e].slot_a : edges_[e].slot_b; }
  int Other(int v, int e) const { return edges_[e].a == v ? edges_[e].b : edges_[e].a; }
  // The whole target as a structure (module i = vertex i).
  Structure AsStructure() const;
  // The structure induced by a subset of vertices and a subset of edges, with
  // vertices renumbered in the given order.
  Structure Induced(const std::vector<int>& vertices, const std::vector<int>& edges) const;
  // Lattice cells (module 0 at the origin, orientation 0), for N with an exact
  // lattice; otherwise rounded coordinates (structure.h).
  const std::vector<Point>& cells() const { return cells_; }

 private:
  std::string name_;
  int connectors_ = 0;
  std::vector<Edge> edges_;
  std::vector<std::vector<Neighbor>> neighbors_;
  std::vector<Point> cells_;
};

// Flipping the hand of a ruleset or structure: hop h >= 2 becomes N + 2 - h.
int MirrorHop(int h, int connectors);

}  // namespace flotilla::synth
