#include "world/assemblies.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace flotilla::world {

namespace {
constexpr double kOverlap = 1.0 - 1e-3;  // closer than one spacing (less rounding) overlaps
}  // namespace

Assemblies::Assemblies(const synth::Target& target, int modules)
    : target_(target),
      n_(target.connectors()),
      target_id_(synth::ShapeIdOf(target.AsStructure())),
      partner_(static_cast<size_t>(modules) * target.connectors(), -1),
      free_(modules, target.connectors()),
      comp_of_(modules),
      x_(modules, 0.0),
      y_(modules, 0.0),
      orient_(modules, 0),
      bond_index_(static_cast<size_t>(modules) * target.connectors(), -1) {
  comps_.resize(modules);
  for (int m = 0; m < modules; ++m) {
    comp_of_[m] = m;
    comps_[m].members = {m};
  }
  live_components_ = modules;
  for (int m = 0; m < modules; ++m) Classify(m);  // a one-module target counts at once
}

int Assemblies::FreeSlot(int m, int k) const {
  for (int s = 1; s <= n_; ++s) {
    if (partner_[m * n_ + s - 1] < 0 && k-- == 0) return s;
  }
  return 0;
}

int Assemblies::NewComp() {
  ++live_components_;
  if (!free_comps_.empty()) {
    const int c = free_comps_.back();
    free_comps_.pop_back();
    return c;
  }
  comps_.emplace_back();
  return static_cast<int>(comps_.size()) - 1;
}

void Assemblies::Classify(int c) {
  Comp& comp = comps_[c];
  comp.is_target = false;
  const int size = static_cast<int>(comp.members.size());
  if (size > target_.size()) {
    ++wrong_structures_;
    return;
  }
  if (size < target_.size()) return;
  synth::Structure s{n_, size, {}};
  auto index_of = [&](int m) {
    for (int i = 0; i < size; ++i) {
      if (comp.members[i] == m) return i;
    }
    return -1;
  };
  for (int i = 0; i < size; ++i) {
    const int m = comp.members[i];
    for (int sl = 1; sl <= n_; ++sl) {
      const int p = partner(m, sl);
      if (p > m) s.bonds.push_back({i, sl, index_of(p), partner_slot(m, sl)});
    }
  }
  comp.is_target = synth::ShapeIdOf(s) == target_id_;
  if (comp.is_target) {
    ++yield_;
  } else {
    ++wrong_structures_;
  }
}

Assemblies::Placement Assemblies::Place(int stay, int cs, int move, int cm) const {
  // The bond leaves `stay` in direction d; `move` must face back along it.
  const int two_n = 2 * n_;
  const int d = (orient_[stay] + 2 * (cs - 1)) % two_n;
  Placement p;
  p.rot = ((d + n_ - 2 * (cm - 1) - orient_[move]) % two_n + two_n) % two_n;
  const double angle = std::numbers::pi * p.rot / n_, c = std::cos(angle), s = std::sin(angle);
  const double ux = std::cos(std::numbers::pi * d / n_), uy = std::sin(std::numbers::pi * d / n_);
  const double rx = c * x_[move] - s * y_[move], ry = s * x_[move] + c * y_[move];
  const double tx = x_[stay] + ux - rx, ty = y_[stay] + uy - ry;
  const std::vector<int>& mm = comps_[comp_of_[move]].members;
  p.x.resize(mm.size());
  p.y.resize(mm.size());
  for (size_t i = 0; i < mm.size(); ++i) {
    p.x[i] = c * x_[mm[i]] - s * y_[mm[i]] + tx;
    p.y[i] = s * x_[mm[i]] + c * y_[mm[i]] + ty;
  }
  return p;
}

bool Assemblies::Overlap(int comp, const Placement& p) const {
  for (int a : comps_[comp].members) {
    for (size_t j = 0; j < p.x.size(); ++j) {
      const double dx = x_[a] - p.x[j], dy = y_[a] - p.y[j];
      if (dx * dx + dy * dy < kOverlap * kOverlap) return true;
    }
  }
  return false;
}

bool Assemblies::Fits(int x, int cx, int y, int cy) const {
  return !Overlap(comp_of_[x], Place(x, cx, y, cy));
}

bool Assemblies::Bond(int x, int cx, int y, int cy) {
  // Move the smaller component onto the larger one.
  int stay = x, cs = cx, move = y, cm = cy;
  if (comps_[comp_of_[x]].members.size() < comps_[comp_of_[y]].members.size()) {
    std::swap(stay, move);
    std::swap(cs, cm);
  }
  const int sc = comp_of_[stay], mc = comp_of_[move];
  const Placement p = Place(stay, cs, move, cm);
  if (Overlap(sc, p)) return false;
  const std::vector<int>& mm = comps_[mc].members;
  for (size_t i = 0; i < mm.size(); ++i) {
    const int m = mm[i];
    x_[m] = p.x[i];
    y_[m] = p.y[i];
    orient_[m] = (orient_[m] + p.rot) % (2 * n_);
    comp_of_[m] = sc;
  }
  if (comps_[sc].is_target) --yield_;
  if (comps_[mc].is_target) --yield_;
  comps_[sc].members.insert(comps_[sc].members.end(), mm.begin(), mm.end());
  comps_[mc] = {};
  free_comps_.push_back(mc);
  --live_components_;
  partner_[x * n_ + cx - 1] = y * n_ + cy - 1;
  partner_[y * n_ + cy - 1] = x * n_ + cx - 1;
  --free_[x];
  --free_[y];
  const auto [lo, ls] = x < y ? std::pair{x, cx} : std::pair{y, cy};
  bond_index_[lo * n_ + ls - 1] = static_cast<int>(bonds_.size());
  bonds_.push_back({lo, ls});
  Classify(sc);
  return true;
}

void Assemblies::Unbond(int x, int cx) {
  const int y = partner(x, cx), cy = partner_slot(x, cx);
  const int c = comp_of_[x];
  if (comps_[c].is_target) {
    --yield_;
    ++targets_broken_;
  }
  const auto [lo, ls] = x < y ? std::pair{x, cx} : std::pair{y, cy};
  const int i = bond_index_[lo * n_ + ls - 1];
  const BondRef last = bonds_.back();
  bonds_[i] = last;
  bond_index_[last.m * n_ + last.s - 1] = i;
  bonds_.pop_back();
  bond_index_[lo * n_ + ls - 1] = -1;
  partner_[x * n_ + cx - 1] = -1;
  partner_[y * n_ + cy - 1] = -1;
  ++free_[x];
  ++free_[y];
  // Split: what x still reaches stays in c, the rest (y's side) moves out.
  const std::vector<int>& mem = comps_[c].members;
  auto pos = [&](int m) { return static_cast<size_t>(std::find(mem.begin(), mem.end(), m) - mem.begin()); };
  std::vector<char> seen(mem.size(), 0);
  std::vector<int> side{x};
  seen[pos(x)] = 1;
  for (size_t k = 0; k < side.size(); ++k) {
    for (int sl = 1; sl <= n_; ++sl) {
      const int p = partner(side[k], sl);
      if (p >= 0 && !seen[pos(p)]) {
        seen[pos(p)] = 1;
        side.push_back(p);
      }
    }
  }
  std::vector<int> rest;
  for (size_t k = 0; k < mem.size(); ++k) {
    if (!seen[k]) rest.push_back(mem[k]);
  }
  const int nc = NewComp();
  comps_[c].members = std::move(side);
  comps_[nc].members = std::move(rest);
  for (int m : comps_[nc].members) comp_of_[m] = nc;
  Classify(c);
  Classify(nc);
}

}  // namespace flotilla::world
