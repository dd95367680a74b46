// Stage II, ReGroup Subtrees (docs/grammar.md §3): unify blocks by shape
// (phases 1-3), join them by the block-level Linchpin schedule (phase 4) with
// update propagation where P1-P3 require it, and add time-reversal reverse
// rules with markers (3.7).
#include <algorithm>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "synth/gs.h"
#include "synth/schedule.h"
#include "synth/shape_id.h"
#include "synth/synthesis.h"
#include "synth/target_state.h"

namespace flotilla::synth {

namespace {

// Marker labels are numbered after every forward label; until then they are
// placeholders above this base.
constexpr uint32_t kMarkerBase = 0x80000000u;

using LabelPair = std::pair<RelLabel, RelLabel>;

// One BFS tree edge of an update propagation: q (parent) updated with w.
struct PropStep {
  int q, w, edge;
};

struct Propagation {
  int root = -1;
  std::vector<PropStep> steps;  // BFS order
  int depth = 0;                // hops of the longest chain
};

class RgsBuilder {
 public:
  RgsBuilder(const Target& t, const SynthOptions& o)
      : t_(t), n_(t.connectors()), o_(o), gs_(GrowSubtrees(t, o.root, o.smax)),
        state_(t), single_block_(gs_.blocks.size() == 1) {
    for (int v : o.flip) flipped_.insert(gs_.block_of[v]);
  }

  Synthesis Run() {
    BuildTypes();
    PlaceBlocks();
    JoinBlocks();
    NumberMarkers();
    Synthesis s;
    s.options = o_;
    s.ruleset = Ruleset(n_, std::move(rules_));
    s.final_labels = state_.label;
    s.plan = std::move(plan_);
    for (const PlannedEvent& e : s.plan) s.schedule_steps = std::max(s.schedule_steps, e.level);
    s.trace = std::move(trace_);
    return s;
  }

 private:
  struct BlockType {
    ShapeId id;
    int canonical = 0;          // block index of the canonical instance
    Structure shape;            // canonical instance, vertices in build order
    std::vector<Label> final;   // its labels after phases 1-3, by build index
  };

  RelLabel NewLabel() { return Fresh(++label_, n_); }
  RelLabel NewMarker() { return Fresh(kMarkerBase + markers_++, n_); }

  int AddRule(Rule r) {
    rules_.push_back(r);
    const int i = static_cast<int>(rules_.size()) - 1;
    if (r.kind == RuleKind::kUpdate) {
      updates_[{r.lhs[0], r.lhs[1]}] = {i, false};
      updates_[{r.lhs[1], r.lhs[0]}] = {i, true};
    } else if (r.kind == RuleKind::kUnlink) {
      unlinks_.insert({r.lhs[0], r.lhs[1]});
      unlinks_.insert({r.lhs[1], r.lhs[0]});
    }
    return i;
  }

  // The block's internal edges at v in formation order (GS grow order).
  std::vector<std::pair<int, int>> InternalEdges(int block, int v, const TargetState& s) const {
    std::vector<std::pair<int, int>> out;  // (position in grow order, edge)
    const auto& grow = gs_.blocks[block].grow_edges;
    for (const Neighbor& nb : t_.neighbors(v)) {
      if (!s.present[nb.edge] || gs_.block_of[nb.v] != block) continue;
      const auto it = std::find(grow.begin(), grow.end(), nb.edge);
      if (it != grow.end()) out.push_back({static_cast<int>(it - grow.begin()), nb.edge});
    }
    std::sort(out.begin(), out.end());
    return out;
  }

  // PROPAGATE(r, B): BFS over the block's present internal bonds from r,
  // relabelling both ends of every tree edge with fresh labels. `excluded`
  // (the newcomer of a grow event) is not entered.
  Propagation Propagate(TargetState& s, int r, int block, int excluded) {
    Propagation p;
    p.root = r;
    std::unordered_map<int, int> depth{{r, 0}};
    std::vector<int> queue{r};
    for (size_t i = 0; i < queue.size(); ++i) {
      const int q = queue[i];
      for (const auto& [order, e] : InternalEdges(block, q, s)) {
        const int w = t_.Other(q, e);
        if (w == excluded || depth.count(w)) continue;
        depth[w] = depth[q] + 1;
        p.depth = std::max(p.depth, depth[w]);
        queue.push_back(w);
        const Rule u{RuleKind::kUpdate, {s.RelAt(q, e), s.RelAt(w, e)}, {NewLabel(), NewLabel()}, false, {}};
        AddRule(u);
        s.Apply(u, e, q, false);
        p.steps.push_back({q, w, e});
      }
    }
    return p;
  }

  // Applies forward update rules on the block's bonds until none matches: the
  // follow-up updates of a reused (unified) grow rule.
  void UpdateClosure(TargetState& s, int block) {
    for (bool changed = true; changed;) {
      changed = false;
      for (int e : gs_.blocks[block].grow_edges) {
        if (!s.present[e]) continue;
        const int x = t_.edges()[e].a;
        auto it = updates_.find({s.RelAt(x, e), s.RelAt(t_.Other(x, e), e)});
        if (it == updates_.end() || rules_[it->second.first].reverse) continue;
        s.Apply(rules_[it->second.first], e, x, it->second.second);
        changed = true;
      }
    }
  }

  // REV-PROP(q, mu): reverse updates undoing q's BFS subtree, last child first.
  void ReverseProp(const TargetState& s, const Propagation& p, int q, Label mu,
                   const std::unordered_map<int, Label>& pre) {
    std::vector<PropStep> children;
    for (const PropStep& st : p.steps) {
      if (st.q == q) children.push_back(st);
    }
    auto has_children = [&](int w) {
      return std::any_of(p.steps.begin(), p.steps.end(), [w](const PropStep& st) { return st.q == w; });
    };
    for (int i = static_cast<int>(children.size()) - 1; i >= 0; --i) {
      const PropStep& c = children[i];
      const int sq = t_.SlotOf(q, c.edge), sw = t_.SlotOf(c.w, c.edge);
      const RelLabel lhs_q = Rel(mu, sq, n_), lhs_w = s.RelAt(c.w, c.edge);
      const RelLabel q_new = i == 0 ? Rel(pre.at(q), sq, n_) : NewMarker();
      const bool deep = has_children(c.w);
      const RelLabel w_new = deep ? NewMarker() : Rel(pre.at(c.w), sw, n_);
      AddRule({RuleKind::kUpdate, {lhs_q, lhs_w}, {q_new, w_new}, true, {}});
      mu = WriteBack(q_new, sq, n_);
      if (deep) ReverseProp(s, p, c.w, WriteBack(w_new, sw, n_), pre);
    }
  }

  // The reverse rules of a link event on edge e between x and y (3.7).
  int Reverse(const TargetState& s, int e, int x, int y, RelLabel post_x, RelLabel post_y,
              const Propagation* prop_x, const Propagation* prop_y,
              const std::unordered_map<int, Label>& pre) {
    const bool px = prop_x && !prop_x->steps.empty(), py = prop_y && !prop_y->steps.empty();
    const Rule unlink{RuleKind::kUnlink,
                      {s.RelAt(x, e), s.RelAt(y, e)},
                      {px ? post_x : Rel(pre.at(x), t_.SlotOf(x, e), n_),
                       py ? post_y : Rel(pre.at(y), t_.SlotOf(y, e), n_)},
                      false,
                      {}};
    const int own = AddRule(unlink);
    if (px) ReverseProp(s, *prop_x, x, WriteBack(post_x, t_.SlotOf(x, e), n_), pre);
    if (py) ReverseProp(s, *prop_y, y, WriteBack(post_y, t_.SlotOf(y, e), n_), pre);
    return own;
  }

  void Record(const TargetState& s, int e, bool final, int own, int level, int depth) {
    plan_.push_back({e, level, final, depth});
    if (!o_.record_trace) return;
    trace_.push_back({e, final, own, s.Component(t_.edges()[e].a), s.label, s.present});
  }

  std::unordered_map<int, Label> Snapshot(const TargetState& s, std::initializer_list<int> blocks) {
    std::unordered_map<int, Label> pre;
    for (int b : blocks) {
      for (int v : gs_.blocks[b].vertices) pre[v] = s.label[v];
    }
    return pre;
  }

  Structure ShapeOf(int block) const {
    return t_.Induced(gs_.blocks[block].vertices, gs_.blocks[block].grow_edges);
  }

  // Phases 1-3: one canonical build per block type, unified by left side.
  void BuildTypes() {
    type_of_.assign(gs_.blocks.size(), -1);
    std::map<ShapeId, int> by_id;
    for (int b = 0; b < static_cast<int>(gs_.blocks.size()); ++b) {
      Structure shape = ShapeOf(b);
      ShapeId id = ShapeIdOf(shape);
      auto [it, fresh] = by_id.emplace(id, static_cast<int>(types_.size()));
      type_of_[b] = it->second;
      if (!fresh) continue;
      types_.push_back({std::move(id), b, std::move(shape), {}});
      BuildType(types_.back());
    }
  }

  void BuildType(BlockType& type) {
    const Block& block = gs_.blocks[type.canonical];
    TargetState scratch(t_);
    const int grows = static_cast<int>(block.grow_edges.size());
    for (int g = 0; g < grows; ++g) {
      const int e = block.grow_edges[g];
      const int c = block.vertices[g + 1];  // the newcomer
      const int p = t_.Other(c, e);
      const RelLabel lp = scratch.RelAt(p, e), lc = scratch.RelAt(c, e);
      const auto pre = Snapshot(scratch, {type.canonical});
      const auto key = std::minmax(lp, lc);
      if (auto it = grow_rules_.find(key); it != grow_rules_.end()) {
        const Rule& r = rules_[it->second];
        scratch.Apply(r, e, p, !(r.lhs[0] == lp));
        UpdateClosure(scratch, type.canonical);
        continue;
      }
      const RelLabel a = NewLabel(), b = NewLabel();
      const Rule link{RuleKind::kLink, {lp, lc}, {a, b}, false, {}};
      grow_rules_[key] = AddRule(link);
      scratch.Apply(link, e, p, false);
      Propagation prop;
      if (g + 2 >= 3) prop = Propagate(scratch, p, type.canonical, c);
      const bool final = single_block_ && g + 1 == grows;
      const int own = final ? -1 : Reverse(scratch, e, p, c, a, b, &prop, nullptr, pre);
      Record(scratch, e, final, own, g + 1, prop.depth);
    }
    for (int v : block.vertices) type.final.push_back(scratch.label[v]);
  }

  // Every block instance takes its type's final labels through a congruence.
  void PlaceBlocks() {
    for (int b = 0; b < static_cast<int>(gs_.blocks.size()); ++b) {
      const BlockType& type = types_[type_of_[b]];
      const Block& block = gs_.blocks[b];
      const auto all = Congruences(ShapeOf(b), type.shape);
      const Congruence& cg = flipped_.count(b) ? all.back() : all.front();
      for (size_t i = 0; i < block.vertices.size(); ++i) {
        Label l = type.final[cg.module[i]];
        if (n_ != 0 && l.n != 0) {  // the canonical slot n is this vertex's slot s
          l.n = static_cast<uint16_t>(((l.n - 1 - cg.slot_shift[i]) % n_ + n_) % n_ + 1);
        }
        state_.label[block.vertices[i]] = l;
      }
      for (int e : block.grow_edges) state_.present[e] = 1;
    }
  }

  // P2: a present bond at the block, other than `skip`, matches an unlink.
  bool LockNeeded(int block, int skip) const {
    for (int u : gs_.blocks[block].vertices) {
      for (const Neighbor& nb : t_.neighbors(u)) {
        if (nb.edge == skip || !state_.present[nb.edge]) continue;
        if (unlinks_.count({state_.RelAt(u, nb.edge), state_.RelAt(nb.v, nb.edge)})) return true;
      }
    }
    return false;
  }

  // Phase 4: the block-level Linchpin schedule.
  void JoinBlocks() {
    std::vector<int> ready(gs_.blocks.size());
    for (size_t b = 0; b < ready.size(); ++b) ready[b] = static_cast<int>(gs_.blocks[b].vertices.size()) - 1;
    const std::vector<ScheduledJoin> joins = ScheduleJoins(t_, gs_, ready, JoinOrientation::kGsParent);
    std::vector<char> joined(gs_.blocks.size(), 0);
    for (size_t ji = 0; ji < joins.size(); ++ji) {
      const ScheduledJoin& j = joins[ji];
      const int e = j.edge, k = j.first, v = j.second;
      const int bk = gs_.block_of[k], bv = gs_.block_of[v];
      const auto pre = Snapshot(state_, {bk, bv});
      const RelLabel a = NewLabel(), b = NewLabel();
      const Rule link{RuleKind::kLink, {state_.RelAt(k, e), state_.RelAt(v, e)}, {a, b}, false, {}};
      AddRule(link);
      state_.Apply(link, e, k, false);
      bool need[2];
      const int sides[2] = {k, v};
      for (int i = 0; i < 2; ++i) {
        const int s = sides[i], bs = gs_.block_of[s];
        const bool p1 = !joined[bs];
        const bool p2 = LockNeeded(bs, e);
        bool p3 = false;
        for (size_t nj = ji + 1; nj < joins.size(); ++nj) {
          const ScheduledJoin& next = joins[nj];
          const int in_block = gs_.block_of[next.first] == bs    ? next.first
                               : gs_.block_of[next.second] == bs ? next.second
                                                                 : -1;
          if (in_block < 0) continue;
          p3 = in_block != s;
          break;
        }
        need[i] = gs_.blocks[bs].vertices.size() > 1 && (p1 || p2 || p3);
      }
      Propagation prop[2];
      for (int i = 0; i < 2; ++i) {
        if (need[i]) prop[i] = Propagate(state_, sides[i], gs_.block_of[sides[i]], -1);
      }
      joined[bk] = joined[bv] = 1;
      const int own = j.final ? -1 : Reverse(state_, e, k, v, a, b, &prop[0], &prop[1], pre);
      Record(state_, e, j.final, own, j.level, std::max(prop[0].depth, prop[1].depth));
    }
  }

  void NumberMarkers() {
    for (Rule& r : rules_) {
      for (RelLabel* l : {&r.lhs[0], &r.lhs[1], &r.rhs[0], &r.rhs[1]}) {
        if (l->a >= kMarkerBase) l->a = l->a - kMarkerBase + label_ + 1;
      }
    }
  }

  const Target& t_;
  const int n_;
  const SynthOptions o_;
  const GsResult gs_;
  TargetState state_;  // graph B
  const bool single_block_;
  std::set<int> flipped_;
  uint32_t label_ = 0;
  uint32_t markers_ = 0;
  std::vector<Rule> rules_;
  std::map<LabelPair, int> grow_rules_;                    // unordered lhs -> rule
  std::map<LabelPair, std::pair<int, bool>> updates_;      // ordered lhs -> (rule, swapped)
  std::set<LabelPair> unlinks_;                            // ordered lhs, both orientations
  std::vector<BlockType> types_;
  std::vector<int> type_of_;
  std::vector<PlannedEvent> plan_;
  std::vector<TraceEvent> trace_;
};

}  // namespace

Synthesis SynthesizeRgs(const Target& t, const SynthOptions& o) { return RgsBuilder(t, o).Run(); }

}  // namespace flotilla::synth
