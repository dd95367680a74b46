#include "synth/shape_id.h"

#include <algorithm>
#include <cassert>
#include <cstring>
#include <functional>
#include <limits>
#include <tuple>

namespace flotilla::synth {

namespace {

void Append(std::string& out, int64_t v) {
  // Big-endian with the sign bit flipped, so byte order equals numeric order.
  const uint64_t u = static_cast<uint64_t>(v) ^ (1ull << 63);
  char buf[8];
  for (int i = 0; i < 8; ++i) buf[i] = static_cast<char>((u >> (56 - 8 * i)) & 0xff);
  out.append(buf, 8);
}

// The key for lattice N, on Points (no per-module allocation).
std::string PointKey(const Structure& s, int rho) {
  std::vector<Point> pts = Embed(s, 0, rho);
  int64_t min_x = std::numeric_limits<int64_t>::max(), min_y = min_x;
  for (const Point& p : pts) {
    min_x = std::min(min_x, p.x);
    min_y = std::min(min_y, p.y);
  }
  for (Point& p : pts) p = {p.x - min_x, p.y - min_y};
  std::vector<Point> cells = pts;
  std::sort(cells.begin(), cells.end());
  std::vector<std::pair<Point, Point>> bonds;
  bonds.reserve(s.bonds.size());
  for (const StructBond& b : s.bonds) bonds.push_back(std::minmax(pts[b.u], pts[b.v]));
  std::sort(bonds.begin(), bonds.end());
  std::string key;
  key.reserve(8 * (2 + 2 * cells.size() + 4 * bonds.size()));
  Append(key, s.connectors);
  Append(key, s.size);
  for (const Point& p : cells) {
    Append(key, p.x);
    Append(key, p.y);
  }
  for (const auto& [p, q] : bonds) {
    for (int64_t v : {p.x, p.y, q.x, q.y}) Append(key, v);
  }
  return key;
}

std::string LatticeKey(const Structure& s, int rho) {
  if (ExactLattice(s.connectors)) return PointKey(s, rho);
  std::vector<std::vector<int64_t>> pts = ExactEmbed(s, 0, rho);
  // Translate so that every coordinate's minimum is 0 (the paper's "all
  // coordinates positive"); canonical under translation.
  const size_t dims = pts.empty() ? 0 : pts[0].size();
  for (size_t d = 0; d < dims; ++d) {
    int64_t lo = std::numeric_limits<int64_t>::max();
    for (const auto& p : pts) lo = std::min(lo, p[d]);
    for (auto& p : pts) p[d] -= lo;
  }
  std::vector<std::vector<int64_t>> cells = pts;
  std::sort(cells.begin(), cells.end());
  std::vector<std::pair<std::vector<int64_t>, std::vector<int64_t>>> bonds;
  bonds.reserve(s.bonds.size());
  for (const StructBond& b : s.bonds) bonds.push_back(std::minmax(pts[b.u], pts[b.v]));
  std::sort(bonds.begin(), bonds.end());
  std::string key;
  key.reserve(8 * (2 + dims * (cells.size() + 2 * bonds.size())));
  Append(key, s.connectors);
  Append(key, s.size);
  for (const auto& p : cells) {
    for (int64_t v : p) Append(key, v);
  }
  for (const auto& [p, q] : bonds) {
    for (int64_t v : p) Append(key, v);
    for (int64_t v : q) Append(key, v);
  }
  return key;
}

}  // namespace

std::string AhuCode(int size, const std::vector<std::pair<int, int>>& edges) {
  if (size == 0) return "";
  std::vector<std::vector<int>> adj(size);
  for (auto [a, b] : edges) {
    adj[a].push_back(b);
    adj[b].push_back(a);
  }
  // Centres: peel leaves layer by layer.
  std::vector<int> degree(size), layer;
  for (int v = 0; v < size; ++v) {
    degree[v] = static_cast<int>(adj[v].size());
    if (degree[v] <= 1) layer.push_back(v);
  }
  int remaining = size;
  while (remaining > 2) {
    remaining -= static_cast<int>(layer.size());
    std::vector<int> next;
    for (int v : layer) {
      for (int w : adj[v]) {
        if (--degree[w] == 1) next.push_back(w);
      }
    }
    layer = std::move(next);
  }
  // Encode rooted at a centre, iteratively (targets may be long chains).
  auto encode = [&](int root) {
    std::vector<int> order, parent(size, -1);
    std::vector<int> stack{root};
    parent[root] = root;
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      order.push_back(v);
      for (int w : adj[v]) {
        if (parent[w] < 0) {
          parent[w] = v;
          stack.push_back(w);
        }
      }
    }
    std::vector<std::vector<std::string>> child_codes(size);
    std::vector<std::string> code(size);
    for (auto it = order.rbegin(); it != order.rend(); ++it) {
      const int v = *it;
      auto& kids = child_codes[v];
      std::sort(kids.begin(), kids.end());
      std::string c = "(";
      for (auto& k : kids) c += k;
      c += ")";
      kids.clear();
      kids.shrink_to_fit();
      if (v == root) return c;
      child_codes[parent[v]].push_back(std::move(c));
    }
    return std::string();
  };
  std::string best = encode(layer[0]);
  if (layer.size() > 1) best = std::min(best, encode(layer[1]));
  return best;
}

ShapeId ShapeIdOf(const Structure& s, int* automorphisms) {
  if (s.connectors == 0) {
    std::vector<std::pair<int, int>> edges;
    for (const StructBond& b : s.bonds) edges.push_back({b.u, b.v});
    if (automorphisms) *automorphisms = 1;
    return "A" + AhuCode(s.size, edges);
  }
  const int n = s.connectors;
  // Rotations mapping bond directions onto bond directions, in units of pi/N.
  const int step = n % 2 == 0 ? 2 : 1;
  std::string best;
  int count = 0;
  for (int rho = 0; rho < 2 * n; rho += step) {
    std::string key = LatticeKey(s, rho);
    if (count == 0 || key < best) {
      best = std::move(key);
      count = 1;
    } else if (key == best) {
      ++count;
    }
  }
  if (automorphisms) *automorphisms = count;
  return best;
}

std::vector<Congruence> Congruences(const Structure& from, const Structure& to, size_t limit) {
  std::vector<Congruence> out;
  const int n = from.connectors, size = from.size;
  if (to.connectors != n || to.size != size || to.bonds.size() != from.bonds.size()) return out;
  // Parent link of each module of `from` (its bond to an earlier module).
  struct Link {
    int parent = -1, parent_slot = 0, slot = 0;
  };
  std::vector<Link> link(size);
  for (const StructBond& b : from.bonds) {
    const auto [p, sp, c, sc] = b.u < b.v ? std::tuple{b.u, b.su, b.v, b.sv}
                                          : std::tuple{b.v, b.sv, b.u, b.su};
    assert(link[c].parent < 0 && "from must be a tree in build order");
    link[c] = {p, sp, sc};
  }
  // Adjacency of `to`: (neighbour, my slot, its slot), ascending neighbour.
  struct Adj {
    int v, slot, v_slot;
  };
  std::vector<std::vector<Adj>> adj(size);
  for (const StructBond& b : to.bonds) {
    adj[b.u].push_back({b.v, b.su, b.sv});
    adj[b.v].push_back({b.u, b.sv, b.su});
  }
  for (auto& a : adj) std::sort(a.begin(), a.end(), [](auto& x, auto& y) { return x.v < y.v; });

  auto mod = [n](int x) { return n == 0 ? 0 : ((x % n) + n) % n; };
  Congruence cur{std::vector<int>(size, -1), std::vector<int>(size, 0)};
  std::vector<bool> used(size, false), shift_known(size, false);
  std::function<void(int)> place = [&](int i) {
    if (out.size() >= limit) return;
    if (i == size) {
      out.push_back(cur);
      return;
    }
    const Link& l = link[i];
    const int pi = cur.module[l.parent];
    for (const Adj& a : adj[pi]) {
      if (used[a.v]) continue;
      bool set_parent_shift = false;
      if (n != 0) {
        const int parent_shift = mod(a.slot - l.parent_slot);
        if (shift_known[l.parent]) {
          if (cur.slot_shift[l.parent] != parent_shift) continue;
        } else {
          cur.slot_shift[l.parent] = parent_shift;
          shift_known[l.parent] = set_parent_shift = true;
        }
        cur.slot_shift[i] = mod(a.v_slot - l.slot);
        shift_known[i] = true;
      }
      cur.module[i] = a.v;
      used[a.v] = true;
      place(i + 1);
      used[a.v] = false;
      shift_known[i] = false;
      if (set_parent_shift) shift_known[l.parent] = false;
    }
  };
  for (int c = 0; c < size && out.size() < limit; ++c) {
    cur.module[0] = c;
    cur.slot_shift[0] = 0;
    used[c] = true;
    if (size == 1) {
      out.push_back(cur);
    } else {
      place(1);
    }
    used[c] = false;
  }
  return out;
}

}  // namespace flotilla::synth
