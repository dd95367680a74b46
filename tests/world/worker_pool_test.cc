// The worker pool: every index of a loop is run once, in ranges that are
// consecutive and in order, whatever the threads; loops follow each other
// without mixing, also with more threads than the machine has cores (a
// worker not scheduled holds up no loop it took no range of).
#include "world/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

namespace flotilla::world {
namespace {

TEST(WorkerPoolTest, EveryIndexRunsOnceInConsecutiveRanges) {
  for (int threads : {1, 2, 3, 5}) {
    WorkerPool pool(threads);
    for (int n : {0, 1, 7, 64, 1000, 1001}) {
      std::vector<int> hits(static_cast<size_t>(n), 0);
      std::vector<std::pair<int, int>> ranges(static_cast<size_t>(pool.Ranges(n, 10)), {-1, -1});
      pool.For(n, 10, [&](int r, int begin, int end) {
        ranges[static_cast<size_t>(r)] = {begin, end};
        for (int i = begin; i < end; ++i) ++hits[static_cast<size_t>(i)];
      });
      for (int i = 0; i < n; ++i) EXPECT_EQ(hits[static_cast<size_t>(i)], 1) << threads << " threads, n " << n;
      int next = 0;
      for (const auto& [begin, end] : ranges) {
        if (begin < 0) continue;  // an empty range is not run
        EXPECT_EQ(begin, next);
        next = end;
      }
      EXPECT_EQ(next, n);
    }
  }
}

TEST(WorkerPoolTest, RangesAreNoShorterThanAskedAndAFewAThread) {
  WorkerPool pool(4);
  constexpr int kMost = 4 * WorkerPool::kRangesPerThread;
  EXPECT_EQ(pool.Ranges(0, 10), 1);
  EXPECT_EQ(pool.Ranges(25, 10), 2);
  EXPECT_EQ(pool.Ranges(1000, 10), kMost);
  EXPECT_EQ(pool.Ranges(1000, 0), kMost);
  EXPECT_EQ(WorkerPool(1).Ranges(1000, 1), 1);
  EXPECT_EQ(WorkerPool(0).threads(), 1);
}

// Many short loops back to back, as a physics step makes them: each sees
// the values the loop before it wrote.
TEST(WorkerPoolTest, LoopsFollowEachOtherInOrder) {
  WorkerPool pool(3);
  std::vector<int> v(300, 0);
  for (int loop = 0; loop < 2000; ++loop) {
    pool.For(static_cast<int>(v.size()), 1, [&](int, int begin, int end) {
      for (int i = begin; i < end; ++i) v[static_cast<size_t>(i)] = v[static_cast<size_t>(i)] + 1;
    });
  }
  for (int x : v) EXPECT_EQ(x, 2000);
}

TEST(WorkerPoolTest, MoreThreadsThanCoresStillRunEveryLoopWhole) {
  WorkerPool pool(static_cast<int>(std::thread::hardware_concurrency()) * 3 + 1);
  std::vector<int> v(1000, 0);
  for (int loop = 0; loop < 500; ++loop) {
    pool.For(static_cast<int>(v.size()), 1, [&](int, int begin, int end) {
      for (int i = begin; i < end; ++i) v[static_cast<size_t>(i)] = v[static_cast<size_t>(i)] + 1;
    });
  }
  for (int x : v) EXPECT_EQ(x, 500);
}

}  // namespace
}  // namespace flotilla::world
