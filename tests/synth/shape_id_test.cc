// Shape identifier cases of docs/grammar.md §7.8.
#include "synth/shape_id.h"

#include <gtest/gtest.h>

#include "tests/synth/test_targets.h"

namespace flotilla::synth {
namespace {

using testing::Cells;
using testing::Lattice;

ShapeId Id(const Cells& cells, int* autos = nullptr) {
  return ShapeIdOf(Lattice(cells).AsStructure(), autos);
}

Cells Transform(Cells c, int quarter_turns, int dx = 0, int dy = 0) {
  for (auto& [x, y] : c) {
    for (int i = 0; i < quarter_turns; ++i) {
      const int nx = -y, ny = x;
      x = nx;
      y = ny;
    }
    x += dx;
    y += dy;
  }
  return c;
}

TEST(ShapeIdTest, InvariantToRotationAndTranslation) {
  const Cells chain = testing::ChainCells(6);
  EXPECT_EQ(Id(chain), Id(Transform(chain, 1)));
  EXPECT_EQ(Id(chain), Id(Transform(chain, 0, 7, -3)));
  for (int q = 1; q < 4; ++q) EXPECT_EQ(Id(testing::kCross6), Id(Transform(testing::kCross6, q)));
}

TEST(ShapeIdTest, MirrorImagesAreDistinct) { EXPECT_NE(Id(testing::kL4), Id(testing::kJ4)); }

TEST(ShapeIdTest, DifferentShapesDiffer) {
  Cells tripod_minus_leg_end = testing::kTripod7;
  tripod_minus_leg_end.erase(tripod_minus_leg_end.begin());  // (-2,0)
  EXPECT_NE(Id(testing::kCross6), Id(tripod_minus_leg_end));
  EXPECT_NE(Id(testing::kCross6), Id(testing::ChainCells(6)));
}

TEST(ShapeIdTest, Automorphisms) {
  int a = 0;
  Id(testing::ChainCells(6), &a);
  EXPECT_EQ(a, 2);
  Id({{0, 0}}, &a);
  EXPECT_EQ(a, 4);
  Id(testing::kPlus9, &a);
  EXPECT_EQ(a, 4);
  Id(testing::kL4, &a);
  EXPECT_EQ(a, 1);
}

Structure Square(std::vector<StructBond> bonds) { return {4, 4, std::move(bonds)}; }

TEST(ShapeIdTest, BondsArePartOfTheIdentifier) {
  // 2x2 block: 0 (0,0), 1 (1,0), 2 (1,1), 3 (0,1).
  const StructBond b01{0, 1, 1, 3}, b12{1, 2, 2, 4}, b23{2, 3, 3, 1}, b30{3, 4, 0, 2};
  const Structure u_path = Square({b01, b12, b23});
  const Structure ring = Square({b01, b12, b23, b30});
  const Structure u_rotated = Square({b12, b23, b30});
  EXPECT_NE(ShapeIdOf(u_path), ShapeIdOf(ring));
  EXPECT_EQ(ShapeIdOf(u_path), ShapeIdOf(u_rotated));
}

TEST(ShapeIdTest, AbstractTreesByAhu) {
  std::vector<std::pair<int, int>> path{{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}};
  std::vector<std::pair<int, int>> renumbered{{3, 5}, {5, 0}, {0, 2}, {2, 1}, {1, 4}};
  EXPECT_EQ(AhuCode(6, path), AhuCode(6, renumbered));
  std::vector<std::pair<int, int>> star{{0, 1}, {0, 2}, {0, 3}}, path4{{0, 1}, {1, 2}, {2, 3}};
  EXPECT_NE(AhuCode(4, star), AhuCode(4, path4));
}

TEST(ShapeIdTest, HexagonalModulesUseExactEisensteinCoordinates) {
  // N = 6: a straight chain of three along slot 1/4, and the same turned by 60 degrees.
  const Structure straight{6, 3, {{0, 1, 1, 4}, {1, 1, 2, 4}}};
  const Structure turned{6, 3, {{0, 2, 1, 5}, {1, 2, 2, 5}}};
  const Structure bent{6, 3, {{0, 1, 1, 4}, {1, 2, 2, 5}}};
  EXPECT_EQ(ShapeIdOf(straight), ShapeIdOf(turned));
  EXPECT_NE(ShapeIdOf(straight), ShapeIdOf(bent));
}

TEST(ShapeIdTest, OtherConnectorCountsUseExactCyclotomicCoordinates) {
  // N = 5: a dimer through slots 1-1 equals one through slots 3-2 (both straight pairs).
  EXPECT_EQ(ShapeIdOf({5, 2, {{0, 1, 1, 1}}}), ShapeIdOf({5, 2, {{0, 3, 1, 2}}}));
  // A bent trimer is mirror-symmetric; a bent four-chain is chiral.
  const Structure a{5, 3, {{0, 1, 1, 1}, {1, 2, 2, 1}}}, b{5, 3, {{0, 1, 1, 1}, {1, 5, 2, 1}}};
  EXPECT_EQ(ShapeIdOf(a), ShapeIdOf(b));
  const Structure z{5, 4, {{0, 1, 1, 1}, {1, 2, 2, 1}, {2, 3, 3, 1}}};
  const Structure s_mirror{5, 4, {{0, 1, 1, 1}, {1, 5, 2, 1}, {2, 4, 3, 1}}};
  EXPECT_NE(ShapeIdOf(z), ShapeIdOf(s_mirror));
  // The same bent trimer reached along different paths has the same id: no
  // rounding differences (positions are exact in Z[e^{i pi/5}]).
  const Structure c{5, 3, {{1, 1, 0, 1}, {2, 1, 1, 2}}};
  EXPECT_EQ(ShapeIdOf(a), ShapeIdOf(c));
}

TEST(CongruenceTest, ChainHasTwoCongruencesOntoItself) {
  const Structure s = Lattice(testing::ChainCells(3)).AsStructure();
  const auto all = Congruences(s, s);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].module, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(all[1].module, (std::vector<int>{2, 1, 0}));
  EXPECT_EQ(all[1].MapSlot(0, 1, 4), 3);  // east end turned west
}

TEST(CongruenceTest, MirrorImagesHaveNone) {
  EXPECT_TRUE(Congruences(Lattice(testing::kL4).AsStructure(), Lattice(testing::kJ4).AsStructure()).empty());
}

}  // namespace
}  // namespace flotilla::synth
