#include "synth/schedule.h"

#include <algorithm>
#include <tuple>

namespace flotilla::synth {

namespace {

class Scheduler {
 public:
  Scheduler(const Target& t, const GsResult& gs, const std::vector<int>& ready,
            JoinOrientation orientation)
      : t_(t), gs_(gs), ready_(ready), orientation_(orientation), subtree_(t.size(), 1) {
    // Subtree sizes in the GS tree: deepest vertices first.
    std::vector<int> order(t.size());
    for (int v = 0; v < t.size(); ++v) order[v] = v;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return gs.depth[a] > gs.depth[b]; });
    for (int v : order) {
      if (gs.parent[v] >= 0) subtree_[gs.parent[v]] += subtree_[v];
    }
  }

  std::vector<ScheduledJoin> Run() {
    // The FINAL edge: the block-tree edge that splits the vertices most evenly,
    // ties to the latest in pre-order.
    int best = -1;
    int best_max = 0;
    for (int e = 0; e < static_cast<int>(t_.edges().size()); ++e) {
      if (!IsBlockEdge(e)) continue;
      const int child = ChildOf(e);
      const int m = std::max(subtree_[child], t_.size() - subtree_[child]);
      if (best < 0 || m < best_max || (m == best_max && gs_.edge_pre[e] > gs_.edge_pre[best])) {
        best = e;
        best_max = m;
      }
    }
    if (best < 0) return {};
    const Edge& fe = t_.edges()[best];
    const int ra = Handle(fe.a, best), rb = Handle(fe.b, best);
    int first = fe.a, second = fe.b;
    const bool a_is_parent = gs_.parent[fe.b] == fe.a;
    const int parent = a_is_parent ? fe.a : fe.b, child = a_is_parent ? fe.b : fe.a;
    if (orientation_ == JoinOrientation::kGsParent) {
      first = parent;
      second = child;
    } else {
      const int sa = SideSize(fe.a, best), sb = SideSize(fe.b, best);
      if (sa == sb) {
        first = parent;
        second = child;
      } else if (sb < sa) {
        std::swap(first, second);
      }
    }
    joins_.push_back({best, first, second, 1 + std::max(ra, rb), true});
    std::stable_sort(joins_.begin(), joins_.end(), [&](const ScheduledJoin& x, const ScheduledJoin& y) {
      return std::tuple(x.final, x.level, gs_.edge_pre[x.edge]) <
             std::tuple(y.final, y.level, gs_.edge_pre[y.edge]);
    });
    return std::move(joins_);
  }

 private:
  bool IsBlockEdge(int e) const {
    return gs_.block_of[t_.edges()[e].a] != gs_.block_of[t_.edges()[e].b];
  }
  int ChildOf(int e) const {
    const Edge& ed = t_.edges()[e];
    return gs_.parent[ed.b] == ed.a ? ed.b : ed.a;
  }
  // Vertices on x's side of edge e.
  int SideSize(int x, int e) const {
    const int child = ChildOf(e);
    return x == child ? subtree_[child] : t_.size() - subtree_[child];
  }

  // HB(P, h): P is the piece on h's side of edge `in`; returns its ready level.
  int Handle(int h, int in) {
    const int hb = gs_.block_of[h];
    int cur = ready_[hb];
    struct Child {
      int ready, pre, x, c, edge;
    };
    std::vector<Child> children;
    for (int x : gs_.blocks[hb].vertices) {
      for (const Neighbor& nb : t_.neighbors(x)) {
        if (nb.edge == in || gs_.block_of[nb.v] == hb) continue;
        children.push_back({Handle(nb.v, nb.edge), gs_.edge_pre[nb.edge], x, nb.v, nb.edge});
      }
    }
    std::sort(children.begin(), children.end(),
              [](const Child& a, const Child& b) { return std::tie(a.ready, a.pre) < std::tie(b.ready, b.pre); });
    int attached = static_cast<int>(gs_.blocks[hb].vertices.size());  // H plus attached pieces
    for (const Child& ch : children) {
      const int level = 1 + std::max(cur, ch.ready);
      const int piece = SideSize(ch.c, ch.edge);
      int first = ch.x, second = ch.c;
      if (orientation_ == JoinOrientation::kGsParent) {
        if (gs_.parent[ch.x] == ch.c) std::swap(first, second);
      } else if (piece <= attached) {
        std::swap(first, second);  // the smaller piece first; ties: the non-handle piece C
      }
      joins_.push_back({ch.edge, first, second, level, false});
      attached += piece;
      cur = level;
    }
    return cur;
  }

  const Target& t_;
  const GsResult& gs_;
  const std::vector<int>& ready_;
  const JoinOrientation orientation_;
  std::vector<int> subtree_;
  std::vector<ScheduledJoin> joins_;
};

}  // namespace

std::vector<ScheduledJoin> ScheduleJoins(const Target& t, const GsResult& gs,
                                         const std::vector<int>& ready,
                                         JoinOrientation orientation) {
  return Scheduler(t, gs, ready, orientation).Run();
}

}  // namespace flotilla::synth
