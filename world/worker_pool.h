// A fixed set of threads that one simulation shares out its per-body loops
// to (the tank's drag, Bullet's narrowphase and integration): For(n, ...)
// cuts [0, n) into one contiguous range a thread, runs the first on the
// calling thread and returns once every range is done.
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

  // The ranges For(n, min_range, ...) cuts [0, n) into: as many as the
  // threads, but none shorter than `min_range` (at least one).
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

 private:
  using Fn = void (*)(const void* body, int range, int begin, int end);
  void Run(int n, int ranges, Fn fn, const void* body);
  void Work(int worker);
  void RunRange(int r) const;

  const int threads_;
  std::vector<std::thread> workers_;
  // The loop being run: written before `generation_` is raised.
  Fn fn_ = nullptr;
  const void* body_ = nullptr;
  int n_ = 0, ranges_ = 0;
  std::atomic<uint32_t> generation_{0};  // raised once a loop; a worker's wake-up
  std::atomic<int> pending_{0};          // ranges of this loop not yet done by workers
  std::atomic<bool> stop_{false};
};

}  // namespace flotilla::world
