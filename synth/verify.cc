#include "synth/verify.h"

#include <algorithm>
#include <deque>
#include <limits>
#include <map>
#include <set>
#include <tuple>
#include <unordered_map>

#include "synth/shape_id.h"

namespace flotilla::synth {

namespace {

constexpr int kClosureLimit = 100000;

// One connected component: labels by module and its bonds.
struct Comp {
  std::vector<Label> label;
  std::vector<StructBond> bonds;
  int size() const { return static_cast<int>(label.size()); }
};

struct State {
  std::vector<Comp> comps;
  std::vector<std::string> keys;  // canonical key of each component, sorted
};

// A transition, as it acted on the components of the state it left.
struct Move {
  enum Kind { kLink, kUnlink, kUpdate } kind = kLink;
  uint32_t rule = 0;
  size_t a = 0, b = 0;  // the components (b: the second of a link)
};

void Append(std::string& out, int64_t v) {
  // Big-endian with the sign bit flipped, so byte order equals numeric order.
  const uint64_t u = static_cast<uint64_t>(v) ^ (1ull << 63);
  char buf[8];
  for (int i = 0; i < 8; ++i) buf[i] = static_cast<char>((u >> (56 - 8 * i)) & 0xff);
  out.append(buf, 8);
}

class Explorer {
 public:
  // `instant_shapes`: asynchronous exploration, against the shapes the
  // instant model forms.
  Explorer(const Ruleset& rs, const Target& t, const VerifyOptions& o,
           const std::set<ShapeId>* instant_shapes = nullptr)
      : rs_(rs), t_(t), o_(o), n_(t.connectors()), target_id_(ShapeIdOf(t.AsStructure())),
        async_(instant_shapes != nullptr), locked_(async_ && o.locked), instant_shapes_(instant_shapes) {
    for (const Rule& r : rs.rules()) {
      if (r.kind != RuleKind::kLink) continue;
      link_lhs_.insert(r.lhs[0]);
      link_lhs_.insert(r.lhs[1]);
    }
  }

  StatusOr<VerifyReport> Run() {
    VerifyReport rep;
    rep.modules = o_.modules;
    rep.max_yield = o_.modules / t_.size();
    rep.async = async_;
    rep.locked = locked_;
    if (Status st = Explore(rep); !st.ok()) return st;
    rep.states = states_.size();
    rep.transitions = edges_.size();
    const std::vector<int> yield = Classify(rep);
    if (rep.complete && rep.max_yield > 0) FindDeadlocks(yield, rep);
    return rep;
  }

  // Every shape (unlabelled) of more than one module in the states found.
  std::set<ShapeId> Shapes() const {
    std::set<ShapeId> out;
    std::set<std::string> keys;
    for (const State& s : states_) {
      for (size_t c = 0; c < s.comps.size(); ++c) {
        if (s.comps[c].size() > 1 && keys.insert(s.keys[c]).second) out.insert(ShapeIdOf(StructOf(s.comps[c])));
      }
    }
    return out;
  }

 private:
  // Breadth first from the isolated modules, up to max_states.
  Status Explore(VerifyReport& rep) {
    State init;
    for (int i = 0; i < o_.modules; ++i) init.comps.push_back({{Label{}}, {}});
    Normalize(init);
    Intern(std::move(init), -1, {});
    for (size_t s = 0; s < states_.size(); ++s) {
      if (states_.size() >= o_.max_states) {
        rep.complete = false;
        break;
      }
      if (o_.progress && (s & 0xFFFF) == 0xFFFF) o_.progress(states_.size(), s);
      std::vector<std::pair<State, Move>> next;
      if (Status st = Successors(states_[s], next); !st.ok()) return st;
      std::set<int> targets;  // distinct successor configurations
      for (auto& [ns, move] : next) targets.insert(Intern(std::move(ns), static_cast<int>(s), move));
      for (int id : targets) edges_.push_back({static_cast<int>(s), id});
    }
    return Status::Ok();
  }

  // Every state's yield; stable wrong structures and absorbing targets;
  // asynchronously, shapes the instant model never forms, and the way to
  // the first wrong structure (states are numbered in breadth-first order).
  std::vector<int> Classify(VerifyReport& rep) {
    std::vector<int> yield(states_.size(), 0);
    std::set<std::string> wrong_seen;
    std::set<ShapeId> shapes_seen;
    int first_wrong = -1;
    for (size_t s = 0; s < states_.size(); ++s) {
      const State& st = states_[s];
      for (size_t c = 0; c < st.comps.size(); ++c) {
        const Comp& comp = st.comps[c];
        const bool is_target = IsTarget(st.keys[c], comp);
        if (is_target) ++yield[s];
        const bool changeable = Changeable(comp);
        if (is_target && changeable && (!async_ || Quiescent(comp))) rep.target_absorbing = false;
        bool wrong = false;
        if (!is_target && !changeable) {
          wrong = true;
          if (wrong_seen.insert(st.keys[c]).second) rep.stable_wrong.push_back(Describe(comp));
        }
        if (async_ && comp.size() > 1) {
          const ShapeId shape = ShapeIdOf(StructOf(comp));
          if (!instant_shapes_->count(shape)) {
            wrong = true;
            if (shapes_seen.insert(shape).second) rep.wrong_shapes.push_back(Describe(comp));
          }
        }
        if (wrong && first_wrong < 0) first_wrong = static_cast<int>(s);
      }
    }
    if (async_ && first_wrong >= 0) rep.trace = Trace(first_wrong);
    return yield;
  }

  // States from which no path reaches the maximum yield (backwards from the
  // states at it).
  void FindDeadlocks(const std::vector<int>& yield, VerifyReport& rep) const {
    std::vector<std::vector<int>> back(states_.size());
    for (auto [from, to] : edges_) back[to].push_back(from);
    std::vector<char> good(states_.size(), 0);
    std::deque<int> queue;
    for (size_t s = 0; s < states_.size(); ++s) {
      if (yield[s] == rep.max_yield) {
        good[s] = 1;
        queue.push_back(static_cast<int>(s));
      }
    }
    while (!queue.empty()) {
      const int s = queue.front();
      queue.pop_front();
      for (int p : back[s]) {
        if (!good[p]) {
          good[p] = 1;
          queue.push_back(p);
        }
      }
    }
    for (size_t s = 0; s < states_.size(); ++s) {
      if (good[s]) continue;
      if (rep.deadlocked_states++ == 0) rep.example_deadlock = DescribeState(states_[s]);
    }
  }

  Structure StructOf(const Comp& c) const { return {n_, c.size(), c.bonds}; }

  // No update rule matches a bond of it: nothing is in flight.
  bool Quiescent(const Comp& c) const {
    for (const StructBond& b : c.bonds) {
      if (!rs_.Find(RuleKind::kUpdate, Rel(c.label[b.u], b.su, n_), Rel(c.label[b.v], b.sv, n_)).empty()) return false;
    }
    return true;
  }

  // The transitions from the initial state to `s`, one line each.
  std::vector<std::string> Trace(int s) const {
    std::vector<std::string> lines;
    for (int at = s; parent_[at].first >= 0; at = parent_[at].first) {
      const State& from = states_[parent_[at].first];
      const Move& m = parent_[at].second;
      const std::string rule = ToString(rs_.rule(m.rule), n_);
      switch (m.kind) {
        case Move::kLink:
          lines.push_back("link " + rule + " joins [" + Describe(from.comps[m.a]) + "] and [" +
                          Describe(from.comps[m.b]) + "]");
          break;
        case Move::kUnlink: lines.push_back("unlink " + rule + " cuts [" + Describe(from.comps[m.a]) + "]"); break;
        case Move::kUpdate:
          lines.push_back("update " + rule + " delivered in [" + Describe(from.comps[m.a]) + "]");
          break;
      }
    }
    std::reverse(lines.begin(), lines.end());
    lines.push_back("reaches: " + DescribeState(states_[s]));
    return lines;
  }

  bool IsTarget(const std::string& key, const Comp& c) {
    if (c.size() != t_.size()) return false;
    auto it = is_target_.find(key);
    if (it == is_target_.end()) it = is_target_.emplace(key, ShapeIdOf(StructOf(c)) == target_id_).first;
    return it->second;
  }

  std::vector<int> FreeSlots(const Comp& c, int m) const {
    std::vector<char> used(n_ + 1, 0);
    for (const StructBond& b : c.bonds) {
      if (b.u == m) used[b.su] = 1;
      if (b.v == m) used[b.sv] = 1;
    }
    std::vector<int> free;
    for (int s = 1; s <= n_; ++s) {
      if (!used[s]) free.push_back(s);
    }
    return free;
  }

  // Whether any rule could ever act on this component.
  bool Changeable(const Comp& c) const {
    for (const StructBond& b : c.bonds) {
      if (!rs_.Find(RuleKind::kUnlink, Rel(c.label[b.u], b.su, n_), Rel(c.label[b.v], b.sv, n_)).empty()) return true;
      if (!rs_.Find(RuleKind::kUpdate, Rel(c.label[b.u], b.su, n_), Rel(c.label[b.v], b.sv, n_)).empty()) return true;
    }
    for (int m = 0; m < c.size(); ++m) {
      for (int s : FreeSlots(c, m)) {
        if (link_lhs_.count(Rel(c.label[m], s, n_))) return true;
      }
    }
    return false;
  }

  // Canonical key of a labelled component: the smallest over rotations of
  // (modules as (x, y, orientation, l_a, l_n), bonds as cell pairs).
  std::string Key(const Comp& c) const {
    const Structure s = StructOf(c);
    const int step = n_ % 2 == 0 ? 2 : 1;
    std::string best;
    for (int rho = 0; rho < 2 * n_; rho += step) {
      std::vector<int> orient;
      std::vector<std::vector<int64_t>> pts;
      if (ExactLattice(n_)) {  // two coordinates, without a vector per module
        const std::vector<Point> p = Embed(s, 0, rho, &orient);
        pts.reserve(p.size());
        for (const Point& q : p) pts.push_back({q.x, q.y});
      } else {
        pts = ExactEmbed(s, 0, rho, &orient);
      }
      const size_t dims = pts[0].size();
      for (size_t d = 0; d < dims; ++d) {
        int64_t lo = std::numeric_limits<int64_t>::max();
        for (const auto& p : pts) lo = std::min(lo, p[d]);
        for (auto& p : pts) p[d] -= lo;
      }
      // A module is (position, l_a, direction of its most recent connector):
      // its connectors are identical, so only where l_n points matters, not
      // which number the slot has. An isolated module can turn freely.
      std::vector<std::tuple<std::vector<int64_t>, uint32_t, int>> mods;
      mods.reserve(c.size());
      for (int i = 0; i < c.size(); ++i) {
        const int ln = c.label[i].n;
        const int dir = ln == 0 ? -1 : c.bonds.empty() ? 0 : (orient[i] + 2 * (ln - 1)) % (2 * n_);
        mods.push_back({pts[i], c.label[i].a, dir});
      }
      std::sort(mods.begin(), mods.end());
      std::vector<std::pair<std::vector<int64_t>, std::vector<int64_t>>> bonds;
      for (const StructBond& b : c.bonds) bonds.push_back(std::minmax(pts[b.u], pts[b.v]));
      std::sort(bonds.begin(), bonds.end());
      std::string key;
      for (const auto& [p, a, dir] : mods) {
        for (int64_t v : p) Append(key, v);
        Append(key, a);
        Append(key, dir);
      }
      Append(key, -1);
      for (const auto& [p, q] : bonds) {
        for (int64_t v : p) Append(key, v);
        for (int64_t v : q) Append(key, v);
      }
      if (best.empty() || key < best) best = std::move(key);
      if (c.bonds.empty()) break;  // one module: all rotations are alike
    }
    return best;
  }

  void Normalize(State& s) const {
    std::vector<std::pair<std::string, Comp>> items;
    for (Comp& c : s.comps) items.push_back({Key(c), std::move(c)});
    std::sort(items.begin(), items.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    s.comps.clear();
    s.keys.clear();
    for (auto& [k, c] : items) {
      s.keys.push_back(std::move(k));
      s.comps.push_back(std::move(c));
    }
  }

  int Intern(State s, int parent, const Move& move) {
    std::string key;
    for (const std::string& k : s.keys) {
      Append(key, static_cast<int64_t>(k.size()));
      key += k;
    }
    auto [it, fresh] = ids_.emplace(std::move(key), static_cast<int>(states_.size()));
    if (fresh) {
      states_.push_back(std::move(s));
      parent_.push_back({parent, move});
    }
    return it->second;
  }

  bool Overlaps(const Comp& c) const {
    const std::vector<Point> pts = Embed(StructOf(c), 0, 0);
    if (ExactLattice(n_)) {
      std::set<Point> seen(pts.begin(), pts.end());
      return seen.size() != pts.size();
    }
    for (size_t i = 0; i < pts.size(); ++i) {
      for (size_t j = i + 1; j < pts.size(); ++j) {
        const double dx = static_cast<double>(pts[i].x - pts[j].x), dy = static_cast<double>(pts[i].y - pts[j].y);
        if (dx * dx + dy * dy < (1e6 - 1e3) * (1e6 - 1e3)) return true;
      }
    }
    return false;
  }

  Status Closure(Comp& c) const {
    for (int applied = 0;;) {
      bool changed = false;
      for (const StructBond& b : c.bonds) {
        const auto matches = rs_.Find(RuleKind::kUpdate, Rel(c.label[b.u], b.su, n_), Rel(c.label[b.v], b.sv, n_));
        if (matches.empty()) continue;
        for (const Match& m : matches) {
          if (m.rule != matches[0].rule) {
            return Status::InvalidArgument("two update rules match one bond: " + ToString(rs_.rule(matches[0].rule), n_) +
                                           " and " + ToString(rs_.rule(m.rule), n_));
          }
        }
        const Rule& r = rs_.rule(matches[0].rule);
        c.label[b.u] = WriteBack(r.rhs[matches[0].swapped ? 1 : 0], b.su, n_);
        c.label[b.v] = WriteBack(r.rhs[matches[0].swapped ? 0 : 1], b.sv, n_);
        changed = true;
        if (++applied > kClosureLimit) {
          return Status::InvalidArgument("update rules never come to rest (more than 100000 in a row)");
        }
      }
      if (!changed) return Status::Ok();
    }
  }

  // Splits a component along its bonds into connected parts.
  std::vector<Comp> Split(const Comp& c) const {
    std::vector<int> part(c.size(), -1);
    std::vector<Comp> out;
    std::vector<int> local(c.size());
    for (int s = 0; s < c.size(); ++s) {
      if (part[s] >= 0) continue;
      const int p = static_cast<int>(out.size());
      out.emplace_back();
      std::vector<int> stack{s};
      part[s] = p;
      while (!stack.empty()) {
        const int m = stack.back();
        stack.pop_back();
        local[m] = out[p].size();
        out[p].label.push_back(c.label[m]);
        for (const StructBond& b : c.bonds) {
          for (auto [x, y] : {std::pair{b.u, b.v}, std::pair{b.v, b.u}}) {
            if (x == m && part[y] < 0) {
              part[y] = p;
              stack.push_back(y);
            }
          }
        }
      }
    }
    for (const StructBond& b : c.bonds) out[part[b.u]].bonds.push_back({local[b.u], b.su, local[b.v], b.sv});
    return out;
  }

  // The state with components `drop` replaced by `add`; only the new
  // components need their keys computed.
  State Replace(const State& s, std::initializer_list<size_t> drop, std::vector<Comp> add) const {
    std::vector<std::pair<std::string, Comp>> items;
    items.reserve(s.comps.size() + add.size());
    for (size_t i = 0; i < s.comps.size(); ++i) {
      if (std::find(drop.begin(), drop.end(), i) == drop.end()) items.push_back({s.keys[i], s.comps[i]});
    }
    for (Comp& c : add) {
      std::string k = Key(c);
      items.push_back({std::move(k), std::move(c)});
    }
    std::sort(items.begin(), items.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    State ns;
    for (auto& [k, c] : items) {
      ns.keys.push_back(std::move(k));
      ns.comps.push_back(std::move(c));
    }
    return ns;
  }

  // Asynchronously no closure: each update is delivered by a transition.
  Status Settle(Comp& c) const { return async_ ? Status::Ok() : Closure(c); }

  Status Successors(const State& s, std::vector<std::pair<State, Move>>& out) const {
    std::set<std::pair<std::string, std::string>> pairs_done;
    for (size_t i = 0; i < s.comps.size(); ++i) {
      for (size_t j = i + 1; j < s.comps.size(); ++j) {
        if (!pairs_done.insert({s.keys[i], s.keys[j]}).second) continue;
        const Comp &a = s.comps[i], &b = s.comps[j];
        if (locked_ && !(Quiescent(a) && Quiescent(b))) continue;
        for (int x = 0; x < a.size(); ++x) {
          for (int cx : FreeSlots(a, x)) {
            const RelLabel rx = Rel(a.label[x], cx, n_);
            for (int y = 0; y < b.size(); ++y) {
              for (int cy : FreeSlots(b, y)) {
                for (const Match& m : rs_.Find(RuleKind::kLink, rx, Rel(b.label[y], cy, n_))) {
                  const Rule& r = rs_.rule(m.rule);
                  Comp u = a;
                  const int off = a.size();
                  u.label.insert(u.label.end(), b.label.begin(), b.label.end());
                  for (const StructBond& bb : b.bonds) u.bonds.push_back({bb.u + off, bb.su, bb.v + off, bb.sv});
                  u.bonds.push_back({x, cx, y + off, cy});
                  if (Overlaps(u)) continue;
                  u.label[x] = WriteBack(r.rhs[m.swapped ? 1 : 0], cx, n_);
                  u.label[y + off] = WriteBack(r.rhs[m.swapped ? 0 : 1], cy, n_);
                  if (Status st = Settle(u); !st.ok()) return st;
                  std::vector<Comp> add;
                  add.push_back(std::move(u));
                  out.push_back({Replace(s, {i, j}, std::move(add)), {Move::kLink, m.rule, i, j}});
                }
              }
            }
          }
        }
      }
    }
    std::set<std::string> comps_done;
    for (size_t i = 0; i < s.comps.size(); ++i) {
      if (!comps_done.insert(s.keys[i]).second) continue;
      const Comp& c = s.comps[i];
      const bool may_unlink = !locked_ || Quiescent(c);
      for (size_t bi = 0; bi < c.bonds.size(); ++bi) {
        const StructBond& b = c.bonds[bi];
        const std::span<const Match> unlinks =
            may_unlink ? rs_.Find(RuleKind::kUnlink, Rel(c.label[b.u], b.su, n_), Rel(c.label[b.v], b.sv, n_))
                       : std::span<const Match>{};
        for (const Match& m : unlinks) {
          const Rule& r = rs_.rule(m.rule);
          Comp cut = c;
          cut.bonds.erase(cut.bonds.begin() + static_cast<long>(bi));
          cut.label[b.u] = WriteBack(r.rhs[m.swapped ? 1 : 0], b.su, n_);
          cut.label[b.v] = WriteBack(r.rhs[m.swapped ? 0 : 1], b.sv, n_);
          std::vector<Comp> parts = Split(cut);
          for (Comp& p : parts) {
            if (Status st = Settle(p); !st.ok()) return st;
          }
          out.push_back({Replace(s, {i}, std::move(parts)), {Move::kUnlink, m.rule, i, 0}});
        }
        if (!async_) continue;
        // An update in flight along this bond, delivered.
        const auto updates = rs_.Find(RuleKind::kUpdate, Rel(c.label[b.u], b.su, n_), Rel(c.label[b.v], b.sv, n_));
        for (const Match& m : updates) {
          if (m.rule != updates[0].rule) {
            return Status::InvalidArgument("two update rules match one bond: " + ToString(rs_.rule(updates[0].rule), n_) +
                                           " and " + ToString(rs_.rule(m.rule), n_));
          }
        }
        if (updates.empty()) continue;
        const Rule& r = rs_.rule(updates[0].rule);
        Comp next = c;
        next.label[b.u] = WriteBack(r.rhs[updates[0].swapped ? 1 : 0], b.su, n_);
        next.label[b.v] = WriteBack(r.rhs[updates[0].swapped ? 0 : 1], b.sv, n_);
        std::vector<Comp> add;
        add.push_back(std::move(next));
        out.push_back({Replace(s, {i}, std::move(add)), {Move::kUpdate, updates[0].rule, i, 0}});
      }
    }
    return Status::Ok();
  }

  // "3 modules: (0,0)=4/1 ...": each module's cell, then l_a/l_n.
  std::string Describe(const Comp& c) const {
    std::vector<Point> pts = Embed(StructOf(c), 0, 0);
    int64_t mx = std::numeric_limits<int64_t>::max(), my = mx;
    for (const Point& p : pts) {
      mx = std::min(mx, p.x);
      my = std::min(my, p.y);
    }
    std::vector<std::tuple<int64_t, int64_t, Label>> mods;
    for (int i = 0; i < c.size(); ++i) mods.push_back({pts[i].x - mx, pts[i].y - my, c.label[i]});
    std::sort(mods.begin(), mods.end());
    std::string out = std::to_string(c.size()) + " module" + (c.size() == 1 ? "" : "s") + ":";
    for (const auto& [x, y, l] : mods) {
      out += " (" + std::to_string(x) + "," + std::to_string(y) + ")=" + std::to_string(l.a) + "/" + std::to_string(l.n);
    }
    return out;
  }

  // Components with their multiplicity, e.g. "9 x [1 module: (0,0)=0/0]".
  std::string DescribeState(const State& s) const {
    std::string out;
    for (size_t i = 0; i < s.comps.size();) {
      size_t j = i;
      while (j < s.comps.size() && s.keys[j] == s.keys[i]) ++j;
      out += (out.empty() ? "" : "; ") + std::to_string(j - i) + " x [" + Describe(s.comps[i]) + "]";
      i = j;
    }
    return out;
  }

  const Ruleset& rs_;
  const Target& t_;
  const VerifyOptions o_;
  const int n_;
  const ShapeId target_id_;
  std::set<RelLabel> link_lhs_;
  const bool async_;
  const bool locked_;  // links and unlinks wait for quiescent components
  const std::set<ShapeId>* instant_shapes_;
  std::unordered_map<std::string, int> ids_;
  std::deque<State> states_;
  std::vector<std::pair<int, Move>> parent_;  // how each state was first reached (-1: the initial one)
  std::vector<std::pair<int, int>> edges_;
  std::unordered_map<std::string, bool> is_target_;
};

}  // namespace

StatusOr<VerifyReport> Verify(const Ruleset& rs, const Target& t, const VerifyOptions& options) {
  if (t.abstract() || rs.abstract()) {
    return Status::FailedPrecondition("verification needs modules with connectors (N >= 2), not an abstract target");
  }
  if (rs.connectors() != t.connectors()) {
    return Status::FailedPrecondition("the ruleset is for N = " + std::to_string(rs.connectors()) +
                                      " but the target has N = " + std::to_string(t.connectors()));
  }
  if (options.modules < 1) return Status::InvalidArgument("verification needs at least one module");
  if (!options.async) return Explorer(rs, t, options).Run();
  // Asynchronous: first the shapes the instant model forms.
  VerifyOptions instant = options;
  instant.async = false;
  Explorer first(rs, t, instant);
  auto base = first.Run();
  if (!base.ok()) return base.status();
  if (!base->complete) {
    return Status::FailedPrecondition("the instant model's exploration stopped at the state limit; raise it");
  }
  const std::set<ShapeId> shapes = first.Shapes();
  return Explorer(rs, t, options, &shapes).Run();
}

}  // namespace flotilla::synth
