#include "world/swarm_state.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace flotilla::world {

namespace {
constexpr int kClosureLimit = 100000;
constexpr double kOverlap = 1.0 - 1e-3;  // closer than one spacing (less rounding) overlaps
}  // namespace

SwarmState::SwarmState(const synth::Ruleset& rules, const synth::Target& target, int modules)
    : rules_(rules),
      target_(target),
      n_(target.connectors()),
      target_id_(synth::ShapeIdOf(target.AsStructure())),
      label_(modules),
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

int SwarmState::FreeSlot(int m, int k) const {
  for (int s = 1; s <= n_; ++s) {
    if (partner_[m * n_ + s - 1] < 0 && k-- == 0) return s;
  }
  return 0;
}

int SwarmState::NewComp() {
  ++live_components_;
  if (!free_comps_.empty()) {
    const int c = free_comps_.back();
    free_comps_.pop_back();
    return c;
  }
  comps_.emplace_back();
  return static_cast<int>(comps_.size()) - 1;
}

void SwarmState::Classify(int c) {
  Comp& comp = comps_[c];
  comp.is_target = false;
  const int size = static_cast<int>(comp.members.size());
  if (size > target_.size()) {
    ++counters_.wrong_structures;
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
    ++counters_.wrong_structures;
  }
}

void SwarmState::AddBond(int x, int cx, int y, int cy) {
  partner_[x * n_ + cx - 1] = y * n_ + cy - 1;
  partner_[y * n_ + cy - 1] = x * n_ + cx - 1;
  --free_[x];
  --free_[y];
  const auto [lo, ls] = x < y ? std::pair{x, cx} : std::pair{y, cy};
  bond_index_[lo * n_ + ls - 1] = static_cast<int>(bonds_.size());
  bonds_.push_back({lo, ls});
}

void SwarmState::RemoveBond(int x, int cx) {
  const int y = partner(x, cx), cy = partner_slot(x, cx);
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
}

bool SwarmState::Overlap(int a_comp, const std::vector<double>& bx, const std::vector<double>& by,
                         const std::vector<int>& b_members) const {
  for (int a : comps_[a_comp].members) {
    for (size_t j = 0; j < b_members.size(); ++j) {
      const double dx = x_[a] - bx[j], dy = y_[a] - by[j];
      if (dx * dx + dy * dy < kOverlap * kOverlap) return true;
    }
  }
  return false;
}

StatusOr<bool> SwarmState::Link(int x, int cx, int y, int cy, uint32_t rule, bool swapped) {
  const synth::Rule& r = rules_.rule(rule);
  const synth::RelLabel gx = r.rhs[swapped ? 1 : 0], gy = r.rhs[swapped ? 0 : 1];
  // Move the smaller component onto the larger one.
  int stay = x, cs = cx, move = y, cm = cy;
  if (comps_[comp_of_[x]].members.size() < comps_[comp_of_[y]].members.size()) {
    std::swap(stay, move);
    std::swap(cs, cm);
  }
  const int sc = comp_of_[stay], mc = comp_of_[move];
  // The bond leaves `stay` in direction d; `move` must face back along it.
  const int two_n = 2 * n_;
  const int d = (orient_[stay] + 2 * (cs - 1)) % two_n;
  const int rot = ((d + n_ - 2 * (cm - 1) - orient_[move]) % two_n + two_n) % two_n;
  const double angle = std::numbers::pi * rot / n_, c = std::cos(angle), s = std::sin(angle);
  const double ux = std::cos(std::numbers::pi * d / n_), uy = std::sin(std::numbers::pi * d / n_);
  const double rx = c * x_[move] - s * y_[move], ry = s * x_[move] + c * y_[move];
  const double tx = x_[stay] + ux - rx, ty = y_[stay] + uy - ry;
  const std::vector<int>& mm = comps_[mc].members;
  std::vector<double> bx(mm.size()), by(mm.size());
  for (size_t i = 0; i < mm.size(); ++i) {
    bx[i] = c * x_[mm[i]] - s * y_[mm[i]] + tx;
    by[i] = s * x_[mm[i]] + c * y_[mm[i]] + ty;
  }
  if (Overlap(sc, bx, by, mm)) {
    ++counters_.geometry_rejects;
    return false;
  }
  for (size_t i = 0; i < mm.size(); ++i) {
    const int m = mm[i];
    x_[m] = bx[i];
    y_[m] = by[i];
    orient_[m] = (orient_[m] + rot) % two_n;
    comp_of_[m] = sc;
  }
  if (comps_[sc].is_target) --yield_;
  if (comps_[mc].is_target) --yield_;
  comps_[sc].members.insert(comps_[sc].members.end(), mm.begin(), mm.end());
  comps_[mc] = {};
  free_comps_.push_back(mc);
  --live_components_;
  AddBond(x, cx, y, cy);
  Write(x, cx, gx);
  Write(y, cy, gy);
  ++counters_.links;
  Classify(sc);
  if (Status st = Closure({x, y}); !st.ok()) return st;
  return true;
}

Status SwarmState::Unlink(int x, int cx, uint32_t rule, bool swapped) {
  const synth::Rule& r = rules_.rule(rule);
  const int y = partner(x, cx), cy = partner_slot(x, cx);
  const int c = comp_of_[x];
  if (comps_[c].is_target) {
    --yield_;
    ++counters_.targets_broken;
  }
  RemoveBond(x, cx);
  Write(x, cx, r.rhs[swapped ? 1 : 0]);
  Write(y, cy, r.rhs[swapped ? 0 : 1]);
  ++counters_.unlinks;
  // Split: what x still reaches stays in c, the rest (y's side) moves out.
  std::vector<int> side{x};
  std::vector<char> seen(comps_[c].members.size(), 0);
  auto pos = [&](int m) {
    const auto& mem = comps_[c].members;
    return static_cast<size_t>(std::find(mem.begin(), mem.end(), m) - mem.begin());
  };
  seen[pos(x)] = 1;
  for (size_t i = 0; i < side.size(); ++i) {
    for (int sl = 1; sl <= n_; ++sl) {
      const int p = partner(side[i], sl);
      if (p >= 0 && !seen[pos(p)]) {
        seen[pos(p)] = 1;
        side.push_back(p);
      }
    }
  }
  const int nc = NewComp();
  std::vector<int> rest;
  for (size_t i = 0; i < comps_[c].members.size(); ++i) {
    if (!seen[i]) rest.push_back(comps_[c].members[i]);
  }
  comps_[c].members = std::move(side);
  comps_[nc].members = std::move(rest);
  for (int m : comps_[nc].members) comp_of_[m] = nc;
  Classify(c);
  Classify(nc);
  return Closure({x, y});
}

Status SwarmState::Closure(std::vector<int> work) {
  int applied = 0;
  while (!work.empty()) {
    const int m = work.back();
    work.pop_back();
    for (int s = 1; s <= n_; ++s) {
      const int p = partner(m, s);
      if (p < 0) continue;
      const int ps = partner_slot(m, s);
      const auto matches = rules_.Find(synth::RuleKind::kUpdate, Rel(m, s), Rel(p, ps));
      if (matches.empty()) continue;
      for (const synth::Match& mt : matches) {
        if (mt.rule != matches[0].rule) {
          return Status::InvalidArgument("two update rules match one bond: " +
                                         synth::ToString(rules_.rule(matches[0].rule), n_) + " and " +
                                         synth::ToString(rules_.rule(mt.rule), n_));
        }
      }
      // A symmetric left side matches both ways; the first is taken, so that
      // updates stay deterministic.
      const synth::Rule& r = rules_.rule(matches[0].rule);
      Write(m, s, r.rhs[matches[0].swapped ? 1 : 0]);
      Write(p, ps, r.rhs[matches[0].swapped ? 0 : 1]);
      ++counters_.updates;
      if (++applied > kClosureLimit) {
        return Status::InvalidArgument("update rules never come to rest (more than 100000 in one closure)");
      }
      work.push_back(m);
      work.push_back(p);
      break;  // m's labels changed: rescan it from its first slot
    }
  }
  return Status::Ok();
}

}  // namespace flotilla::world
