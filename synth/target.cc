#include "synth/target.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <unordered_map>

namespace flotilla::synth {

namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int Find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  bool Unite(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return false;
    parent[a] = b;
    return true;
  }
};

// The slot (1..N) of a module with orientation 0 pointing from cell p to cell
// q, or 0 if the cells are not lattice neighbours.
int SlotToward(int connectors, std::pair<int, int> p, std::pair<int, int> q) {
  const Point d{q.first - p.first, q.second - p.second};
  for (int s = 1; s <= connectors; ++s) {
    if (UnitStep(connectors, 2 * (s - 1)) == d) return s;
  }
  return 0;
}

std::string CellString(std::pair<int, int> c) {
  return "(" + std::to_string(c.first) + "," + std::to_string(c.second) + ")";
}

Status Bad(const std::string& at, const std::string& what) { return Status::InvalidArgument(at + ": " + what); }

// N from the spec: none for an abstract target, 2..64 otherwise.
StatusOr<int> Connectors(const TargetSpec& spec, const SourceLocator& where) {
  if (spec.abstract) {
    if (spec.connectors) return Bad(where.Target(), "an abstract target has no connectors; drop 'connectors'");
    return 0;
  }
  if (!spec.connectors) return Bad(where.Target(), "'connectors' (N >= 2) is required, or 'abstract: true'");
  const int n = *spec.connectors;
  if (n < 2) return Bad(where.Target(), "connectors is " + std::to_string(n) + "; N must be >= 2");
  if (n > 64) return Bad(where.Target(), "connectors is " + std::to_string(n) + "; N must be <= 64");
  return n;
}

// Cells: all or none, only where a lattice gives slots, one module per cell.
Status CheckCells(const TargetSpec& spec, int n, const SourceLocator& where) {
  const bool has_cells = spec.cells[0].has_value();
  std::map<std::pair<int, int>, int> cell_owner;
  for (int i = 0; i < static_cast<int>(spec.cells.size()); ++i) {
    if (spec.cells[i].has_value() != has_cells) {
      return Bad(where.Module(i), has_cells ? "module has no cell, but module 0 has one"
                                            : "module has a cell, but module 0 has none");
    }
    if (!has_cells) continue;
    if (n != 4 && n != 6) {
      return Bad(where.Module(i), "cells are lattice coordinates, defined for N = 4 and N = 6 only"
                                  "; give the bonds' slots instead");
    }
    auto [it, fresh] = cell_owner.emplace(*spec.cells[i], i);
    if (!fresh) {
      return Bad(where.Module(i), "two modules on one cell: modules " + std::to_string(it->second) + " and " +
                                      std::to_string(i) + " are both at " + CellString(*spec.cells[i]));
    }
  }
  return Status::Ok();
}

// A bond's slots: in range, and derived from (or agreeing with) the cells.
StatusOr<BondSpec> ResolveSlots(BondSpec b, const TargetSpec& spec, int n, const std::string& at) {
  if (n == 0) {
    if (b.slot_a || b.slot_b) return Bad(at, "an abstract target has no slots");
    return b;
  }
  for (int s : {b.slot_a, b.slot_b}) {
    if (s < 0 || s > n) return Bad(at, "slot " + std::to_string(s) + " is outside 1.." + std::to_string(n));
  }
  if (!spec.cells[0].has_value()) {
    if (b.slot_a == 0 || b.slot_b == 0) {
      return Bad(at, "slot_a and slot_b (1.." + std::to_string(n) + ") are required when modules have no cells");
    }
    return b;
  }
  const int sa = SlotToward(n, *spec.cells[b.a], *spec.cells[b.b]);
  const int sb = SlotToward(n, *spec.cells[b.b], *spec.cells[b.a]);
  if (sa == 0) {
    return Bad(at, "modules " + std::to_string(b.a) + " at " + CellString(*spec.cells[b.a]) + " and " +
                       std::to_string(b.b) + " at " + CellString(*spec.cells[b.b]) + " are not neighbouring cells");
  }
  if ((b.slot_a && b.slot_a != sa) || (b.slot_b && b.slot_b != sb)) {
    return Bad(at, "slots " + std::to_string(b.slot_a) + "/" + std::to_string(b.slot_b) +
                       " disagree with the cells, which give " + std::to_string(sa) + "/" + std::to_string(sb));
  }
  b.slot_a = sa;
  b.slot_b = sb;
  return b;
}

// The bonds as the spec gives them, checked one by one: modules that exist,
// slots resolved and used once, no cycle; then the tree must be connected.
StatusOr<std::vector<BondSpec>> ResolveBonds(const TargetSpec& spec, int n, const SourceLocator& where) {
  const int size = static_cast<int>(spec.cells.size());
  std::map<std::pair<int, int>, int> slot_owner;  // (module, slot) -> bond
  UnionFind uf(size);
  std::vector<BondSpec> bonds;
  for (size_t e = 0; e < spec.bonds.size(); ++e) {
    const BondSpec& b = spec.bonds[e];
    const std::string at = where.Bond(e);
    for (int m : {b.a, b.b}) {
      if (m < 0 || m >= size) {
        return Bad(at, "module " + std::to_string(m) + " does not exist (the target has " + std::to_string(size) +
                           " modules, 0.." + std::to_string(size - 1) + ")");
      }
    }
    if (b.a == b.b) return Bad(at, "module " + std::to_string(b.a) + " is bonded to itself");
    StatusOr<BondSpec> resolved = ResolveSlots(b, spec, n, at);
    if (!resolved.ok()) return resolved.status();
    if (n != 0) {
      for (auto [m, s] : {std::pair{b.a, resolved->slot_a}, std::pair{b.b, resolved->slot_b}}) {
        auto [it, fresh] = slot_owner.emplace(std::pair{m, s}, static_cast<int>(e));
        if (!fresh) {
          return Bad(at, "slot " + std::to_string(s) + " of module " + std::to_string(m) + " is used twice (also by " +
                             where.Bond(it->second) + ")");
        }
      }
    }
    if (!uf.Unite(b.a, b.b)) {
      return Bad(at, "bond " + std::to_string(b.a) + "-" + std::to_string(b.b) +
                         " closes a cycle; targets must be trees");
    }
    bonds.push_back(*resolved);
  }
  for (int i = 1; i < size; ++i) {
    if (uf.Find(i) != uf.Find(0)) {
      return Bad(where.Module(i), "the target is disconnected: module " + std::to_string(i) +
                                      " is not connected to module 0");
    }
  }
  return bonds;
}

Status Overlap(const SourceLocator& where, int j, int i) {
  return Bad(where.Module(i), "two modules on one cell: modules " + std::to_string(j) + " and " + std::to_string(i) +
                                  " overlap when the bonds are laid out");
}

// Geometry: no two modules may occupy one place. On an exact lattice, one
// cell each; otherwise modules closer than one spacing overlap (bucketed by
// spacing-sized cells).
Status CheckLayout(const std::vector<Point>& cells, int n, const SourceLocator& where) {
  const int size = static_cast<int>(cells.size());
  if (ExactLattice(n)) {
    std::map<Point, int> seen;
    for (int i = 0; i < size; ++i) {
      auto [it, fresh] = seen.emplace(cells[i], i);
      if (!fresh) return Overlap(where, it->second, i);
    }
    return Status::Ok();
  }
  constexpr int64_t kUnit = 1000000;
  constexpr int64_t kTol = 1000;  // 1e-3 spacing absorbs rounding
  std::unordered_map<int64_t, std::vector<int>> grid;
  auto bucket = [](int64_t v) { return v >= 0 ? v / kUnit : -((-v + kUnit - 1) / kUnit); };
  auto key = [](int64_t bx, int64_t by) { return bx * 1000003 + by; };
  for (int i = 0; i < size; ++i) {
    const int64_t bx = bucket(cells[i].x), by = bucket(cells[i].y);
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        auto it = grid.find(key(bx + dx, by + dy));
        if (it == grid.end()) continue;
        for (int j : it->second) {
          const double ddx = static_cast<double>(cells[i].x - cells[j].x);
          const double ddy = static_cast<double>(cells[i].y - cells[j].y);
          if (std::sqrt(ddx * ddx + ddy * ddy) < kUnit - kTol) return Overlap(where, j, i);
        }
      }
    }
    grid[key(bx, by)].push_back(i);
  }
  return Status::Ok();
}

}  // namespace

int MirrorHop(int h, int connectors) {
  if (connectors == 0 || h < 2) return h;
  return connectors + 2 - h;
}

StatusOr<Target> Target::Build(const TargetSpec& spec, const SourceLocator& where) {
  const StatusOr<int> n = Connectors(spec, where);
  if (!n.ok()) return n.status();
  if (spec.cells.empty()) return Bad(where.Target(), "the target is empty: it has no module");
  if (Status s = CheckCells(spec, *n, where); !s.ok()) return s;
  StatusOr<std::vector<BondSpec>> bonds = ResolveBonds(spec, *n, where);
  if (!bonds.ok()) return bonds.status();

  Target t;
  t.name_ = spec.name;
  t.connectors_ = *n;
  t.neighbors_.resize(spec.cells.size());
  for (const BondSpec& b : *bonds) {
    const int ei = static_cast<int>(t.edges_.size());
    t.edges_.push_back({b.a, b.b, b.slot_a, b.slot_b});
    t.neighbors_[b.a].push_back({b.b, ei, b.slot_a, b.slot_b});
    t.neighbors_[b.b].push_back({b.a, ei, b.slot_b, b.slot_a});
  }
  for (auto& nb : t.neighbors_) {
    std::sort(nb.begin(), nb.end(), [](const Neighbor& x, const Neighbor& y) { return x.v < y.v; });
  }
  if (*n != 0) {
    t.cells_ = Embed(t.AsStructure(), 0, 0);
    if (Status s = CheckLayout(t.cells_, *n, where); !s.ok()) return s;
  }
  return t;
}

Structure Target::AsStructure() const {
  Structure s{connectors_, size(), {}};
  for (const Edge& e : edges_) s.bonds.push_back({e.a, e.slot_a, e.b, e.slot_b});
  return s;
}

Structure Target::Induced(const std::vector<int>& vertices, const std::vector<int>& edges) const {
  std::unordered_map<int, int> local;
  for (size_t i = 0; i < vertices.size(); ++i) local[vertices[i]] = static_cast<int>(i);
  Structure s{connectors_, static_cast<int>(vertices.size()), {}};
  for (int ei : edges) {
    const Edge& e = edges_[ei];
    s.bonds.push_back({local.at(e.a), e.slot_a, local.at(e.b), e.slot_b});
  }
  return s;
}

}  // namespace flotilla::synth
