#include "synth/structure.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>

namespace flotilla::synth {

namespace {

constexpr double kRound = 1e6;  // rounded coordinates: units of 1e-6 spacing

// Eisenstein units w^q, q = 0..5, as (x, y) in x + y*w.
constexpr Point kEisenstein[6] = {{1, 0}, {0, 1}, {-1, 1}, {-1, 0}, {0, -1}, {1, -1}};
constexpr Point kSquare[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};

int Mod(int a, int m) { return ((a % m) + m) % m; }

}  // namespace

bool ExactLattice(int connectors) {
  return connectors == 4 || connectors == 3 || connectors == 6;
}

Point UnitStep(int connectors, int k) {
  const int n = connectors;
  k = Mod(k, 2 * n);
  switch (n) {
    case 4: return kSquare[k / 2];
    case 6: return kEisenstein[k / 2];
    case 3: return kEisenstein[k];
    default: {
      const double angle = std::numbers::pi * k / n;
      return {std::llround(std::cos(angle) * kRound), std::llround(std::sin(angle) * kRound)};
    }
  }
}

std::vector<Point> Embed(const Structure& s, int root, int rho, std::vector<int>* orientation) {
  const int n = s.connectors;
  // adjacency by slot: (slot, neighbour, neighbour's slot), ascending slot
  std::vector<std::vector<StructBond>> adj(s.size);
  for (const StructBond& b : s.bonds) {
    adj[b.u].push_back(b);
    adj[b.v].push_back({b.v, b.sv, b.u, b.su});
  }
  for (auto& a : adj) {
    std::sort(a.begin(), a.end(), [](const StructBond& x, const StructBond& y) {
      return x.su < y.su;
    });
  }
  std::vector<int> orient(s.size, -1);
  std::vector<double> fx(s.size, 0.0), fy(s.size, 0.0);  // non-lattice N
  std::vector<Point> pos(s.size);
  const bool exact = ExactLattice(n);
  std::deque<int> queue{root};
  orient[root] = Mod(rho, 2 * n);
  while (!queue.empty()) {
    const int m = queue.front();
    queue.pop_front();
    for (const StructBond& b : adj[m]) {
      const int v = b.v;
      if (orient[v] >= 0) continue;
      // Bond direction out of m, and v's orientation facing back (spec 5.2).
      const int dir = orient[m] + 2 * (b.su - 1);
      orient[v] = Mod(dir + n - 2 * (b.sv - 1), 2 * n);
      if (exact) {
        const Point u = UnitStep(n, dir);
        pos[v] = {pos[m].x + u.x, pos[m].y + u.y};
      } else {
        const double angle = std::numbers::pi * dir / n;
        fx[v] = fx[m] + std::cos(angle);
        fy[v] = fy[m] + std::sin(angle);
      }
      queue.push_back(v);
    }
  }
  if (!exact) {
    for (int i = 0; i < s.size; ++i) pos[i] = {std::llround(fx[i] * kRound), std::llround(fy[i] * kRound)};
  }
  if (orientation) *orientation = std::move(orient);
  return pos;
}

}  // namespace flotilla::synth
