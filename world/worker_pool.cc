#include "world/worker_pool.h"

#include <algorithm>
#include <chrono>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace flotilla::world {

namespace {

// How long a thread polls before it sleeps: longer than most gaps between
// the loops of one physics step (a wake-up from sleep costs tens of
// microseconds on a virtual machine), far shorter than a step of a tank
// large enough to be shared out.
constexpr auto kSpin = std::chrono::microseconds(200);

void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Waits until `a` is no longer `old`; returns what it became.
template <class T>
T AwaitChange(const std::atomic<T>& a, T old) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (int i = 0;; ++i) {
    const T now = a.load(std::memory_order_acquire);
    if (now != old) return now;
    CpuRelax();
    if ((i & 63) == 63 && std::chrono::steady_clock::now() > until) break;
  }
  for (;;) {
    a.wait(old, std::memory_order_acquire);
    const T now = a.load(std::memory_order_acquire);
    if (now != old) return now;
  }
}

}  // namespace

WorkerPool::WorkerPool(int threads) : threads_(std::max(1, threads)) {
  workers_.reserve(static_cast<size_t>(threads_ - 1));
  for (int w = 0; w + 1 < threads_; ++w) workers_.emplace_back([this, w] { Work(w); });
}

WorkerPool::~WorkerPool() {
  stop_.store(true, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  for (std::thread& t : workers_) t.join();
}

int WorkerPool::Ranges(int n, int min_range) const {
  const int by_size = n / std::max(1, min_range);
  return std::clamp(by_size, 1, threads_);
}

void WorkerPool::RunRange(int r) const {
  const auto begin = static_cast<int>(static_cast<int64_t>(n_) * r / ranges_);
  const auto end = static_cast<int>(static_cast<int64_t>(n_) * (r + 1) / ranges_);
  if (begin < end) fn_(body_, r, begin, end);
}

void WorkerPool::Run(int n, int ranges, Fn fn, const void* body) {
  if (ranges <= 1 || workers_.empty()) {
    if (n > 0) fn(body, 0, 0, n);
    return;
  }
  fn_ = fn;
  body_ = body;
  n_ = n;
  ranges_ = ranges;
  // Every worker answers every loop, taking part or not, so that none still
  // reads this loop's fields when the next one writes them.
  const int workers = static_cast<int>(workers_.size());
  pending_.store(workers, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  RunRange(0);
  for (int left = pending_.load(std::memory_order_acquire); left != 0;
       left = pending_.load(std::memory_order_acquire)) {
    AwaitChange(pending_, left);
  }
}

void WorkerPool::Work(int worker) {
  uint32_t seen = 0;
  for (;;) {
    seen = AwaitChange(generation_, seen);
    if (stop_.load(std::memory_order_relaxed)) return;
    if (worker + 1 < ranges_) RunRange(worker + 1);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
  }
}

}  // namespace flotilla::world
