// A connected assembly of modules and slot-to-slot bonds, without labels: the
// input of shape recognition and of geometric checks.
#pragma once

#include <cstdint>
#include <compare>
#include <vector>

namespace flotilla::synth {

// Slot su (1..N) of module u is bonded to slot sv of module v. Abstract
// structures leave slots at 0.
struct StructBond {
  int u = 0, su = 0, v = 0, sv = 0;
};

struct Structure {
  int connectors = 0;  // N, or kAbstract
  int size = 0;        // modules 0..size-1
  std::vector<StructBond> bonds;
};

// A point of the plane in exact coordinates: the integer lattice for N = 4,
// Eisenstein integers x + y*w (w = e^{i pi/3}) for N = 3 and 6, and otherwise
// Cartesian coordinates in units of 1e-6 of the module spacing, rounded (good
// for overlap tests and drawing; comparisons use ExactEmbed).
struct Point {
  int64_t x = 0, y = 0;
  friend auto operator<=>(const Point&, const Point&) = default;
};

// Whether N has a lattice (4, 3, 6) that Point represents exactly.
bool ExactLattice(int connectors);

// Lays a connected structure in the plane: module `root` at the origin with
// orientation `rho` (in units of pi/N), then breadth-first over bonds, each
// module's slots in ascending order (spec 5.2). `orientation`, if given,
// receives each module's orientation in units of pi/N, modulo 2N. Modules not
// reached (a disconnected structure) stay at the origin with orientation -1.
std::vector<Point> Embed(const Structure& s, int root, int rho,
                         std::vector<int>* orientation = nullptr);

// Exact coordinates of every module, for comparing layouts: {x, y} of Embed
// where ExactLattice(N); otherwise the coefficients of the position in
// Z[zeta], zeta = e^{i pi/N}, reduced modulo the cyclotomic polynomial
// Phi_2N, which makes the representation unique (no rounding).
std::vector<std::vector<int64_t>> ExactEmbed(const Structure& s, int root, int rho,
                                             std::vector<int>* orientation = nullptr);

// Position difference of one module spacing in direction k*pi/N, exact where
// ExactLattice(N); k must be even for N = 4 and 6.
Point UnitStep(int connectors, int k);

}  // namespace flotilla::synth
