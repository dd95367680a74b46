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

namespace {

using Poly = std::vector<int64_t>;  // coefficient of x^i at index i

// Phi_m(x) = (x^m - 1) / prod_{d | m, d < m} Phi_d(x), exact integer division.
Poly Cyclotomic(int m) {
  Poly num(m + 1, 0);
  num[0] = -1;
  num[m] = 1;
  for (int d = 1; d < m; ++d) {
    if (m % d != 0) continue;
    const Poly den = Cyclotomic(d);
    Poly q(num.size() - den.size() + 1, 0);
    for (int i = static_cast<int>(num.size()) - 1; i >= static_cast<int>(den.size()) - 1; --i) {
      const int64_t c = num[i];  // den is monic
      const int shift = i - static_cast<int>(den.size()) + 1;
      q[shift] = c;
      for (size_t j = 0; j < den.size(); ++j) num[shift + j] -= c * den[j];
    }
    num = q;
  }
  return num;
}

// zeta^k for k = 0..2N-1, each reduced to degree < phi(2N).
std::vector<Poly> RootPowers(int n) {
  const Poly phi = Cyclotomic(2 * n);
  const size_t deg = phi.size() - 1;
  std::vector<Poly> out;
  Poly cur(deg, 0);
  cur[0] = 1;
  for (int k = 0; k < 2 * n; ++k) {
    out.push_back(cur);
    // multiply by zeta: shift up, then reduce x^deg = -(phi[0] + ... + phi[deg-1] x^(deg-1))
    const int64_t top = cur[deg - 1];
    for (size_t i = deg - 1; i > 0; --i) cur[i] = cur[i - 1];
    cur[0] = 0;
    for (size_t i = 0; i < deg; ++i) cur[i] -= top * phi[i];
  }
  return out;
}

}  // namespace

std::vector<std::vector<int64_t>> ExactEmbed(const Structure& s, int root, int rho, std::vector<int>* orientation) {
  std::vector<int> orient;
  const std::vector<Point> pts = Embed(s, root, rho, &orient);
  std::vector<std::vector<int64_t>> out(s.size);
  if (ExactLattice(s.connectors)) {
    for (int i = 0; i < s.size; ++i) out[i] = {pts[i].x, pts[i].y};
  } else {
    // Walk the same breadth-first tree again, summing exact unit steps.
    const int n = s.connectors;
    // Immutable once built: zeta^k for every N that Target accepts (2..64).
    static const std::vector<std::vector<Poly>> kPowers = [] {
      std::vector<std::vector<Poly>> all(65);
      for (int k = 2; k <= 64; ++k) {
        if (!ExactLattice(k)) all[k] = RootPowers(k);
      }
      return all;
    }();
    const std::vector<Poly>& unit = kPowers.at(n);
    std::vector<std::vector<StructBond>> adj(s.size);
    for (const StructBond& b : s.bonds) {
      adj[b.u].push_back(b);
      adj[b.v].push_back({b.v, b.sv, b.u, b.su});
    }
    std::vector<char> seen(s.size, 0);
    std::deque<int> queue{root};
    seen[root] = 1;
    out[root] = Poly(unit[0].size(), 0);
    while (!queue.empty()) {
      const int m = queue.front();
      queue.pop_front();
      for (const StructBond& b : adj[m]) {
        if (seen[b.v]) continue;
        seen[b.v] = 1;
        const Poly& u = unit[Mod(orient[m] + 2 * (b.su - 1), 2 * n)];
        out[b.v] = out[m];
        for (size_t i = 0; i < u.size(); ++i) out[b.v][i] += u[i];
        queue.push_back(b.v);
      }
    }
    for (auto& p : out) {
      if (p.empty()) p = Poly(unit[0].size(), 0);
    }
  }
  if (orientation) *orientation = std::move(orient);
  return out;
}

}  // namespace flotilla::synth
