#include "synth/gs.h"

namespace flotilla::synth {

namespace {

class GsRun {
 public:
  GsRun(const Target& t, int smax) : t_(t), n_(t.connectors()), smax_(smax) {
    const int size = t.size();
    r_.final_labels.assign(size, Label{});
    r_.block_of.assign(size, -1);
    r_.edge_pre.assign(t.edges().size(), -1);
    r_.parent.assign(size, -1);
    r_.depth.assign(size, 0);
  }

  GsResult Run(int root) {
    NewBlock(root);
    uint32_t l = 0;
    Visit(root, -1, l, 0);
    return std::move(r_);
  }

 private:
  void NewBlock(int v) {
    r_.block_of[v] = static_cast<int>(r_.blocks.size());
    r_.blocks.push_back({v, {v}, {}});
  }

  RelLabel RelAt(int v, int e) const { return Rel(r_.final_labels[v], t_.SlotOf(v, e), n_); }

  void Link(int k, int v, int e, uint32_t& l, bool join) {
    const RelLabel lk = RelAt(k, e), lv = RelAt(v, e);
    const uint32_t a = l + 1, b = l + 2;
    l += 2;
    r_.links.push_back({RuleKind::kLink, {lk, lv}, {Fresh(a, n_), Fresh(b, n_)}, false, {}});
    r_.plan.push_back({join, k, v, e});
    r_.final_labels[k] = WriteBack(Fresh(a, n_), t_.SlotOf(k, e), n_);
    r_.final_labels[v] = WriteBack(Fresh(b, n_), t_.SlotOf(v, e), n_);
  }

  // GS(k, parent, l, size) -> size; l is the global label counter.
  int Visit(int k, int parent, uint32_t& l, int size) {
    ++size;
    for (const Neighbor& nb : t_.neighbors(k)) {
      const int v = nb.v;
      if (v == parent) continue;
      r_.edge_pre[nb.edge] = next_pre_++;
      r_.parent[v] = k;
      r_.depth[v] = r_.depth[k] + 1;
      int size_v;
      if (size < smax_) {  // GROW: recruit v into k's sub-assembly
        Link(k, v, nb.edge, l, /*join=*/false);
        const int b = r_.block_of[k];
        r_.block_of[v] = b;
        r_.blocks[b].vertices.push_back(v);
        r_.blocks[b].grow_edges.push_back(nb.edge);
        size_v = size;
      } else {  // v starts a new sub-assembly
        NewBlock(v);
        size_v = 0;
      }
      size_v = Visit(v, k, l, size_v);
      if (size == smax_) {
        Link(k, v, nb.edge, l, /*join=*/true);  // JOIN, v's label read after its subtree
      } else {
        size = size_v;
      }
    }
    return size;
  }

  const Target& t_;
  const int n_;
  const int smax_;
  int next_pre_ = 0;
  GsResult r_;
};

}  // namespace

GsResult GrowSubtrees(const Target& t, int root, int smax) { return GsRun(t, smax).Run(root); }

}  // namespace flotilla::synth
