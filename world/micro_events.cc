#include "world/micro_events.h"

#include <algorithm>
#include <cmath>
#include <numeric>


namespace flotilla::world {

namespace {

constexpr uint64_t kOne = uint64_t{1} << 53;  // a chance of 1, in units of 2^-53
constexpr int kDrawTries = 1000;              // pairs within one component drawn before the exact scan

// The chance the step-by-step sampler's Bernoulli(p) gives, in 2^-53: its
// uniform draw is k 2^-53 with k < 2^53, and it is true when k < p 2^53.
uint64_t Chance(double p) {
  if (!(p > 0)) return 0;
  if (p >= 1) return kOne;
  return static_cast<uint64_t>(std::ceil(std::ldexp(p, 53)));
}

int64_t LcmUpTo(int n) {
  int64_t l = 1;
  for (int64_t k = 2; k <= n; ++k) l = std::lcm(l, k);
  return l;
}

}  // namespace

MicroEventSampler::MicroEventSampler(const synth::Ruleset& rules, const synth::Target& target,
                                     const MicroOptions& o, uint64_t seed, uint64_t run)
    : rules_(rules),
      o_(o),
      state_(rules, target, o.modules, !o.reverse_updates_with_p_rev),
      rng_(seed, run),
      n_(state_.connectors()),
      lcm_(LcmUpTo(state_.connectors())) {
  Index();
  const size_t slots = static_cast<size_t>(state_.modules()) * static_cast<size_t>(n_);
  side_of_.assign(slots, -1);
  pos_.assign(slots, -1);
  bond_c_.assign(slots, 0);
  std::vector<int> all(static_cast<size_t>(state_.modules()));
  std::iota(all.begin(), all.end(), 0);
  Add(all);
}

// The left sides of the link rules, each with the sides it links to and
// the largest chance among the rules that match the pair.
void MicroEventSampler::Index() {
  auto side = [&](synth::RelLabel r) {
    auto [it, fresh] = side_index_.try_emplace(r, static_cast<int>(sides_.size()));
    if (fresh) sides_.push_back(r);
    return it->second;
  };
  std::vector<std::pair<int, int>> pairs;
  for (const synth::Rule& r : rules_.rules()) {
    if (r.kind != synth::RuleKind::kLink) continue;
    const int a = side(r.lhs[0]), b = side(r.lhs[1]);
    pairs.emplace_back(a, b);
    pairs.emplace_back(b, a);
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  partners_.assign(sides_.size(), {});
  for (const auto& [a, b] : pairs) {
    uint64_t top = 0;
    for (const synth::Match& m : rules_.Find(synth::RuleKind::kLink, sides_[a], sides_[b])) {
      top = std::max(top, Chance(rules_.rule(m.rule).p.value_or(1.0)));
    }
    if (top > 0) partners_[static_cast<size_t>(a)].emplace_back(b, top);
  }
  by_side_.assign(sides_.size(), {});
  weight_.assign(sides_.size(), 0);
  reach_.assign(sides_.size(), 0);
  local_.assign(sides_.size(), 0);
}

StatusOr<MicroAdvance> MicroEventSampler::Advance(uint64_t budget) {
  uint64_t skip = budget;
  StatusOr<bool> changed = false;
  switch (o_.mode) {
    case MicroMode::kPair: changed = Pair(skip, budget); break;
    case MicroMode::kPwEdge: changed = PwEdge(skip, budget); break;
    case MicroMode::kPwSweep: changed = PwSweep(skip, budget); break;
  }
  if (!changed.ok()) return changed.status();
  if (skip >= budget) return MicroAdvance{budget, false};
  return MicroAdvance{skip + 1, *changed};
}

// A uniform pair of modules: a link attempt across components, an unlink
// attempt on a bonded pair.
StatusOr<bool> MicroEventSampler::Pair(uint64_t& skip, uint64_t budget) {
  const Wide link_w = LinkWeight();
  const double link = LinkChance(link_w), unlink = 2.0 * static_cast<double>(unlink_sum_) / kOne;
  const double n = state_.modules();
  skip = Skip((link + unlink) / (n * (n - 1)), budget);
  if (skip >= budget) return false;
  if (unlink_sum_ == 0 || (link_w > 0 && rng_.Uniform() * (link + unlink) < link)) return FireLink();
  // A bonded pair is drawn either way round, with the same chance.
  const Assemblies::BondRef b = state_.bonds()[static_cast<size_t>(DrawBond())];
  if (rng_.Below(2) == 0) return Unlink(b.m, b.s, true);
  return Unlink(state_.partner(b.m, b.s), state_.partner_slot(b.m, b.s), true);
}

// A pair across components, then one uniform bond's unlink attempt.
StatusOr<bool> MicroEventSampler::PwEdge(uint64_t& skip, uint64_t budget) {
  const Wide link_w = state_.component_count() >= 2 ? LinkWeight() : 0;
  const double n = state_.modules(), cross = n * (n - 1) - static_cast<double>(same_pairs_);
  const double pl = link_w > 0 ? LinkChance(link_w) / cross : 0;
  const size_t bonds = state_.bonds().size();
  const double pu = bonds > 0 ? static_cast<double>(unlink_sum_) / kOne / static_cast<double>(bonds) : 0;
  const double p = pl + pu - pl * pu;
  skip = Skip(p, budget);
  if (skip >= budget) return false;
  if (unlink_sum_ == 0 || (link_w > 0 && rng_.Uniform() * p < pl)) {
    // The link fired (or was tried and refused): the bond's attempt follows
    // as in any encounter.
    auto l = FireLink();
    if (!l.ok() || state_.bonds().empty()) return l;
    const auto& all = state_.bonds();
    const Assemblies::BondRef b = all[rng_.Below(static_cast<uint32_t>(all.size()))];
    auto u = Unlink(b.m, b.s, false);
    if (!u.ok()) return u;
    return *l || *u;
  }
  const Assemblies::BondRef b = state_.bonds()[static_cast<size_t>(DrawBond())];
  return Unlink(b.m, b.s, true);
}

// A pair across components, then every bond's unlink attempt in turn.
StatusOr<bool> MicroEventSampler::PwSweep(uint64_t& skip, uint64_t budget) {
  const Wide link_w = state_.component_count() >= 2 ? LinkWeight() : 0;
  const double n = state_.modules(), cross = n * (n - 1) - static_cast<double>(same_pairs_);
  const double pl = link_w > 0 ? LinkChance(link_w) / cross : 0;
  const std::vector<Assemblies::BondRef> snapshot = state_.bonds();
  auto chance = [&](const Assemblies::BondRef& b) {
    return bond_c_[static_cast<size_t>(b.m * n_ + b.s - 1)];
  };
  bool certain = false;
  double log_none = 0;
  for (const Assemblies::BondRef& b : snapshot) {
    const uint64_t c = chance(b);
    if (c >= kOne) certain = true;
    if (c > 0 && c < kOne) log_none += std::log1p(-static_cast<double>(c) / kOne);
  }
  const double pu = certain ? 1.0 : unlink_sum_ == 0 ? 0.0 : -std::expm1(log_none);
  const double p = pl + pu - pl * pu;
  skip = Skip(p, budget);
  if (skip >= budget) return false;
  bool changed = false;
  size_t from = 0;
  if (unlink_sum_ == 0 || (link_w > 0 && rng_.Uniform() * p < pl)) {
    auto l = FireLink();
    if (!l.ok()) return l;
    changed = *l;
  } else {
    // The first bond whose attempt fires, in the order the sweep tries them.
    double v = rng_.Uniform() * pu, survive = 1;
    size_t first = snapshot.size();
    for (size_t k = 0; k < snapshot.size(); ++k) {
      const uint64_t c = chance(snapshot[k]);
      if (c == 0) continue;
      first = k;  // the last with a chance, should rounding leave v unspent
      const double t = survive * static_cast<double>(c) / kOne;
      if (v < t) break;
      v -= t;
      survive *= 1 - static_cast<double>(c) / kOne;
    }
    auto u = Unlink(snapshot[first].m, snapshot[first].s, true);
    if (!u.ok()) return u;
    changed = *u;
    from = first + 1;
  }
  // The rest of the sweep, on the bonds as they were when it began (those
  // gone with an earlier unlink's updates skipped), as in any encounter.
  const std::vector<Assemblies::BondRef> rest = from == 0 ? state_.bonds() : snapshot;
  for (size_t k = from; k < rest.size(); ++k) {
    if (state_.partner(rest[k].m, rest[k].s) < 0) continue;
    auto u = Unlink(rest[k].m, rest[k].s, false);
    if (!u.ok()) return u;
    changed |= *u;
  }
  return changed;
}

// How many uneventful encounters come before the next eventful one, whose
// chance is p (budget: none within it).
uint64_t MicroEventSampler::Skip(double p, uint64_t budget) {
  if (!(p > 0)) return budget;
  if (p >= 1) return 0;
  const double u = 1.0 - rng_.Uniform();  // in (0, 1]: the log is finite
  const double k = std::floor(std::log(u) / std::log1p(-p));
  return k >= static_cast<double>(budget) ? budget : static_cast<uint64_t>(k);
}

MicroEventSampler::Wide MicroEventSampler::LinkWeight() {
  Wide all = 0;
  for (size_t i = 0; i < sides_.size(); ++i) {
    reach_[i] = 0;
    if (weight_[i] == 0) continue;
    for (const auto& [j, q] : partners_[i]) reach_[i] += static_cast<Wide>(q) * weight_[static_cast<size_t>(j)];
    all += reach_[i] * weight_[i];
  }
  all_pairs_ = all;
  return all - same_sum_;
}

// The link weight as the sum over ordered pairs of modules of each pair's
// chance to link.
double MicroEventSampler::LinkChance(Wide link) {
  return static_cast<double>(link) / (static_cast<double>(lcm_) * static_cast<double>(lcm_) * kOne);
}

StatusOr<bool> MicroEventSampler::FireLink() {
  int x = 0, cx = 0, y = 0, cy = 0;
  if (!DrawLinkPair(x, cx, y, cy)) return false;
  const auto matches = rules_.Find(synth::RuleKind::kLink, state_.Rel(x, cx), state_.Rel(y, cy));
  if (matches.empty()) return false;
  // The pair was drawn at the largest chance of its rules: one is picked as
  // the step-by-step sampler picks it, and kept at its own over the largest.
  uint64_t top = 0;
  for (const synth::Match& m : matches) top = std::max(top, Chance(rules_.rule(m.rule).p.value_or(1.0)));
  const synth::Match m = matches[rng_.Below(static_cast<uint32_t>(matches.size()))];
  if (!Keep(Chance(rules_.rule(m.rule).p.value_or(1.0)), top)) return false;
  return Changing(x, y, [&] { return state_.Link(x, cx, y, cy, m.rule, m.swapped); });
}

// An ordered pair of free connectors of two components, in proportion to
// their chance to link: a side by its weight and reach, the side it links to
// by its weight and chance, a connector of each by its weight.
bool MicroEventSampler::DrawLinkPair(int& x, int& cx, int& y, int& cy) {
  for (int tries = 0; tries < kDrawTries && all_pairs_ > 0; ++tries) {
    Wide v = Below(all_pairs_);
    size_t i = 0;
    for (; i + 1 < sides_.size(); ++i) {
      const Wide t = reach_[i] * weight_[i];
      if (v < t) break;
      v -= t;
    }
    Wide r = Below(reach_[i]);
    int j = partners_[i].back().first;
    for (const auto& [side, q] : partners_[i]) {
      const Wide t = static_cast<Wide>(q) * weight_[static_cast<size_t>(side)];
      if (r < t) {
        j = side;
        break;
      }
      r -= t;
    }
    const int a = DrawConnector(static_cast<int>(i)), b = DrawConnector(j);
    if (state_.component(a / n_) == state_.component(b / n_)) continue;
    x = a / n_, cx = a % n_ + 1, y = b / n_, cy = b % n_ + 1;
    return true;
  }
  return DrawAnyLinkPair(x, cx, y, cy);
}

// A free connector of `side`, in proportion to its weight (lcm_ over its
// module's free connectors): a uniform one kept with 1 over that count.
int MicroEventSampler::DrawConnector(int side) {
  const std::vector<int>& all = by_side_[static_cast<size_t>(side)];
  for (;;) {
    const int key = all[rng_.Below(static_cast<uint32_t>(all.size()))];
    if (rng_.Below(static_cast<uint32_t>(state_.free_slots(key / n_))) == 0) return key;
  }
}

// The same draw by a scan of every pair: for a swarm whose link weight lies
// almost all within components.
bool MicroEventSampler::DrawAnyLinkPair(int& x, int& cx, int& y, int& cy) {
  std::vector<int> keys;
  for (const std::vector<int>& side : by_side_) keys.insert(keys.end(), side.begin(), side.end());
  auto weight = [&](int a, int b) -> Wide {
    if (state_.component(a / n_) == state_.component(b / n_)) return 0;
    const auto& ps = partners_[static_cast<size_t>(side_of_[static_cast<size_t>(a)])];
    const int sb = side_of_[static_cast<size_t>(b)];
    for (const auto& [side, q] : ps) {
      if (side == sb) return static_cast<Wide>(q) * (lcm_ / state_.free_slots(a / n_)) * (lcm_ / state_.free_slots(b / n_));
    }
    return 0;
  };
  Wide total = 0;
  for (int a : keys) {
    for (int b : keys) total += weight(a, b);
  }
  if (total == 0) return false;
  Wide v = Below(total);
  for (int a : keys) {
    for (int b : keys) {
      const Wide t = weight(a, b);
      if (v < t) {
        x = a / n_, cx = a % n_ + 1, y = b / n_, cy = b % n_ + 1;
        return true;
      }
      v -= t;
    }
  }
  return false;
}

// A bond in proportion to its unlink chance.
int MicroEventSampler::DrawBond() {
  const auto& bonds = state_.bonds();
  Wide v = Below(unlink_sum_);
  int last = 0;
  for (size_t k = 0; k < bonds.size(); ++k) {
    const uint64_t c = bond_c_[static_cast<size_t>(bonds[k].m * n_ + bonds[k].s - 1)];
    if (c == 0) continue;
    last = static_cast<int>(k);
    if (v < c) break;
    v -= c;
  }
  return last;
}

// The reverse rules of the bond at (x, cx), as the step-by-step sampler's
// unlink attempt lists them: its unlinks, and its reverse updates when they
// fire at encounters.
std::span<const synth::Match> MicroEventSampler::Reverse(int x, int cx, std::span<const synth::Match>& updates) const {
  const int y = state_.partner(x, cx), cy = state_.partner_slot(x, cx);
  const synth::RelLabel rx = state_.Rel(x, cx), ry = state_.Rel(y, cy);
  updates = {};
  if (o_.reverse_updates_with_p_rev) {
    const auto u = rules_.Find(synth::RuleKind::kUpdate, rx, ry);
    if (!u.empty() && rules_.rule(u[0].rule).reverse) updates = u;
  }
  return rules_.Find(synth::RuleKind::kUnlink, rx, ry);
}

uint64_t MicroEventSampler::CandidateOf(int x, int cx) const {
  std::span<const synth::Match> updates;
  const std::span<const synth::Match> unlinks = Reverse(x, cx, updates);
  uint64_t top = 0;
  for (const synth::Match& m : unlinks) top = std::max(top, Chance(rules_.rule(m.rule).p.value_or(o_.p_rev)));
  for (const synth::Match& m : updates) top = std::max(top, Chance(rules_.rule(m.rule).p.value_or(o_.p_rev)));
  return top;
}

// An unlink attempt on the bond at (x, cx), its rule picked as the
// step-by-step sampler picks it. Drawn as firing (at the bond's largest
// chance), the rule is kept at its own chance over the largest; tried as
// the rest of an encounter whose first part fired, at its own chance.
StatusOr<bool> MicroEventSampler::Unlink(int x, int cx, bool drawn) {
  std::span<const synth::Match> updates;
  const std::span<const synth::Match> unlinks = Reverse(x, cx, updates);
  const size_t total = unlinks.size() + updates.size();
  if (total == 0) return false;
  const size_t pick = rng_.Below(static_cast<uint32_t>(total));
  const synth::Match m = pick < unlinks.size() ? unlinks[pick] : updates[pick - unlinks.size()];
  const double p = rules_.rule(m.rule).p.value_or(o_.p_rev);
  if (drawn ? !Keep(Chance(p), CandidateOf(x, cx)) : !rng_.Bernoulli(p)) return false;
  return Apply(x, cx, m, pick < unlinks.size());
}

StatusOr<bool> MicroEventSampler::Apply(int x, int cx, synth::Match m, bool unlink) {
  const int y = state_.partner(x, cx);
  return Changing(x, y, [&]() -> StatusOr<bool> {
    const Status s = unlink ? state_.Unlink(x, cx, m.rule, m.swapped) : state_.Update(x, cx, m.rule, m.swapped);
    if (!s.ok()) return s;
    return true;
  });
}

bool MicroEventSampler::Keep(uint64_t chance, uint64_t top) {
  return chance >= top || (chance > 0 && Below(static_cast<Wide>(top)) < static_cast<Wide>(chance));
}

// Uniform in [0, n), n >= 1: the bits n needs, drawn again when too large.
MicroEventSampler::Wide MicroEventSampler::Below(Wide n) {
  __extension__ using Bits = unsigned __int128;
  const Bits top = static_cast<Bits>(n - 1);
  Bits mask = top;
  for (int k = 1; k < 128; k <<= 1) mask |= mask >> k;
  for (;;) {
    Bits r = (static_cast<Bits>(rng_.Next()) << 64) | rng_.Next();
    r &= mask;
    if (r <= top) return static_cast<Wide>(r);
  }
}

template <class Change>
StatusOr<bool> MicroEventSampler::Changing(int x, int y, Change change) {
  std::vector<int> around = state_.assemblies().members(state_.component(x));
  if (y >= 0 && state_.component(y) != state_.component(x)) {
    const std::vector<int>& more = state_.assemblies().members(state_.component(y));
    around.insert(around.end(), more.begin(), more.end());
  }
  Remove(around);
  StatusOr<bool> changed = change();
  Add(around);
  return changed;
}

void MicroEventSampler::Remove(const std::vector<int>& modules) {
  ForComponents(modules, [&](int c) {
    same_sum_ -= same_[static_cast<size_t>(c)];
    const int64_t k = state_.assemblies().component_size(c);
    same_pairs_ -= k * (k - 1);
  });
  for (int m : modules) {
    const int64_t w = state_.free_slots(m) > 0 ? lcm_ / state_.free_slots(m) : 0;
    for (int s = 1; s <= n_; ++s) {
      const size_t key = static_cast<size_t>(m * n_ + s - 1);
      if (side_of_[key] >= 0) {
        weight_[static_cast<size_t>(side_of_[key])] -= w;
        Unlist(static_cast<int>(key));
      }
      unlink_sum_ -= bond_c_[key];
      bond_c_[key] = 0;
    }
  }
}

void MicroEventSampler::Add(const std::vector<int>& modules) {
  for (int m : modules) {
    const int64_t w = state_.free_slots(m) > 0 ? lcm_ / state_.free_slots(m) : 0;
    for (int s = 1; s <= n_; ++s) {
      const size_t key = static_cast<size_t>(m * n_ + s - 1);
      const int p = state_.partner(m, s);
      if (p < 0) {
        const auto it = side_index_.find(state_.Rel(m, s));
        if (it == side_index_.end()) continue;
        weight_[static_cast<size_t>(it->second)] += w;
        List(static_cast<int>(key), it->second);
      } else if (p > m) {
        bond_c_[key] = CandidateOf(m, s);
        unlink_sum_ += bond_c_[key];
      }
    }
  }
  ForComponents(modules, [&](int c) {
    if (same_.size() <= static_cast<size_t>(c)) same_.resize(static_cast<size_t>(c) + 1, 0);
    same_[static_cast<size_t>(c)] = ComponentPairs(c);
    same_sum_ += same_[static_cast<size_t>(c)];
    const int64_t k = state_.assemblies().component_size(c);
    same_pairs_ += k * (k - 1);
  });
}

template <class Each>
void MicroEventSampler::ForComponents(const std::vector<int>& modules, Each each) {
  seen_.clear();
  for (int m : modules) {
    const int c = state_.component(m);
    if (std::find(seen_.begin(), seen_.end(), c) != seen_.end()) continue;
    seen_.push_back(c);
    each(c);
  }
}

// The sum over ordered pairs of the component's own free connectors of
// their chance to link, weighted (what a draw across the swarm must leave out).
MicroEventSampler::Wide MicroEventSampler::ComponentPairs(int component) {
  touched_.clear();
  for (int m : state_.assemblies().members(component)) {
    const int64_t w = state_.free_slots(m) > 0 ? lcm_ / state_.free_slots(m) : 0;
    for (int s = 1; s <= n_; ++s) {
      const int side = side_of_[static_cast<size_t>(m * n_ + s - 1)];
      if (side < 0) continue;
      if (local_[static_cast<size_t>(side)] == 0) touched_.push_back(side);
      local_[static_cast<size_t>(side)] += w;
    }
  }
  Wide sum = 0;
  for (int i : touched_) {
    Wide r = 0;
    for (const auto& [j, q] : partners_[static_cast<size_t>(i)]) r += static_cast<Wide>(q) * local_[static_cast<size_t>(j)];
    sum += r * local_[static_cast<size_t>(i)];
  }
  for (int i : touched_) local_[static_cast<size_t>(i)] = 0;
  return sum;
}

void MicroEventSampler::List(int key, int side) {
  std::vector<int>& all = by_side_[static_cast<size_t>(side)];
  side_of_[static_cast<size_t>(key)] = side;
  pos_[static_cast<size_t>(key)] = static_cast<int>(all.size());
  all.push_back(key);
}

void MicroEventSampler::Unlist(int key) {
  std::vector<int>& all = by_side_[static_cast<size_t>(side_of_[static_cast<size_t>(key)])];
  const int at = pos_[static_cast<size_t>(key)];
  all[static_cast<size_t>(at)] = all.back();
  pos_[static_cast<size_t>(all.back())] = at;
  all.pop_back();
  side_of_[static_cast<size_t>(key)] = -1;
  pos_[static_cast<size_t>(key)] = -1;
}

}  // namespace flotilla::world
