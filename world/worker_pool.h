// A fixed set of threads that one simulation shares out its per-body loops
// to (the tank's drag, Bullet's narrowphase and integration): For(n, ...)
// cuts [0, n) into a few contiguous ranges a thread, which the calling
// thread and the workers take one at a time, and returns once every range
// is done. A worker the system has not scheduled holds up only a range it
// took: the caller takes the rest (on a loaded machine it may do them all).
//
// Results must not depend on the number of threads: a loop body writes only
// what belongs to its own indices, and whatever it appends in order is
// merged range by range (`range` tells which), so that the merge is the
// serial order. Workers poll briefly for the next loop (a physics step has
// several, microseconds apart), then sleep. Bodies must not throw.
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>
#include <type_traits>
#include <vector>

namespace flotilla::world {

class WorkerPool {
 public:
  // `threads` in all, the caller included: threads - 1 workers (none for 1).
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return threads_; }

  // The ranges For(n, min_range, ...) cuts [0, n) into: kRangesPerThread a
  // thread, but none shorter than `min_range` (at least one; one on one
  // thread).
  int Ranges(int n, int min_range) const;

  // body(range, begin, end) for each of Ranges(n, min_range) ranges, in
  // parallel; range r is [n r / R, n (r + 1) / R).
  template <class Body>
  void For(int n, int min_range, const Body& body) {
    static_assert(std::is_invocable_v<const Body&, int, int, int>);
    Run(n, Ranges(n, min_range), [](const void* b, int r, int begin, int end) {
      (*static_cast<const Body*>(b))(r, begin, end);
    }, &body);
  }

 static constexpr int kRangesPerThread = 4;

 private:
  using Fn = void (*)(const void* body, int range, int begin, int end);
  void Run(int n, int ranges, Fn fn, const void* body);
  void Work();
  // Takes and runs ranges of loop `loop` until none is left.
  void TakeRanges(uint32_t loop);

  const int threads_;
  std::vector<std::thread> workers_;
  // The loop being run: written before `next_` names it. A thread reads
  // them only once it holds a range of that loop, which the loop cannot
  // end without.
  Fn fn_ = nullptr;
  const void* body_ = nullptr;
  int n_ = 0;
  // The loop's number (high 32 bits), its ranges (next 16) and the next
  // range to take (low 16): taking is one compare-and-swap.
  std::atomic<uint64_t> next_{0};
  std::atomic<uint32_t> generation_{0};  // raised once a loop; a worker's wake-up
  std::atomic<int> done_{0};             // ranges of this loop done
  std::atomic<bool> stop_{false};
};

}  // namespace flotilla::world
