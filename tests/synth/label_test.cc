#include "synth/label.h"

#include <gtest/gtest.h>

namespace flotilla::synth {
namespace {

TEST(RelTest, HopsForLastEngagedOne) {  // spec 7.2
  const int expected[] = {1, 4, 3, 2};
  for (int c = 1; c <= 4; ++c) EXPECT_EQ(Rel({7, 1}, c, 4).h, expected[c - 1]) << "c=" << c;
}

TEST(RelTest, HopsForLastEngagedThree) {
  const int expected[] = {3, 2, 1, 4};
  for (int c = 1; c <= 4; ++c) EXPECT_EQ(Rel({7, 3}, c, 4).h, expected[c - 1]) << "c=" << c;
}

TEST(RelTest, IsolatedModuleHasHopZeroThroughAnySlot) {
  for (int c = 1; c <= 4; ++c) EXPECT_EQ(Rel({0, 0}, c, 4), (RelLabel{0, 0}));
}

TEST(WriteBackTest, ThroughSlotThree) {
  EXPECT_EQ(WriteBack({9, 1}, 3, 4), (Label{9, 3}));
  EXPECT_EQ(WriteBack({9, 2}, 3, 4), (Label{9, 4}));
  EXPECT_EQ(WriteBack({9, 3}, 3, 4), (Label{9, 1}));
  EXPECT_EQ(WriteBack({9, 4}, 3, 4), (Label{9, 2}));
  EXPECT_EQ(WriteBack({9, 0}, 3, 4), (Label{9, 0}));
}

TEST(WriteBackTest, RoundTripForEveryConnectorCount) {
  for (int n = 2; n <= 8; ++n) {
    for (int c = 1; c <= n; ++c) {
      for (int g = 1; g <= n; ++g) {
        EXPECT_EQ(Rel(WriteBack({5, static_cast<uint16_t>(g)}, c, n), c, n).h, g)
            << "n=" << n << " c=" << c << " g=" << g;
      }
    }
  }
}

TEST(RelTest, AbstractLabelsCarryNoHop) {
  EXPECT_EQ(Rel({4, 0}, 0, kAbstract), (RelLabel{4, 0}));
  EXPECT_EQ(ToString(RelLabel{4, 0}, kAbstract), "4");
  EXPECT_EQ(ToString(RelLabel{4, 2}, 4), "(4,2)");
}

}  // namespace
}  // namespace flotilla::synth
