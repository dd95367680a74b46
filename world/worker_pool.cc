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

namespace {

constexpr uint64_t Word(uint32_t loop, int ranges, int next) {
  return (static_cast<uint64_t>(loop) << 32) | (static_cast<uint64_t>(ranges) << 16) | static_cast<uint64_t>(next);
}
constexpr uint32_t LoopOf(uint64_t w) { return static_cast<uint32_t>(w >> 32); }
constexpr int RangesOf(uint64_t w) { return static_cast<int>((w >> 16) & 0xffff); }
constexpr int NextOf(uint64_t w) { return static_cast<int>(w & 0xffff); }

}  // namespace

WorkerPool::WorkerPool(int threads) : threads_(std::max(1, threads)) {
  workers_.reserve(static_cast<size_t>(threads_ - 1));
  for (int w = 0; w + 1 < threads_; ++w) workers_.emplace_back([this] { Work(); });
}

WorkerPool::~WorkerPool() {
  stop_.store(true, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  for (std::thread& t : workers_) t.join();
}

int WorkerPool::Ranges(int n, int min_range) const {
  if (threads_ == 1) return 1;
  const int by_size = n / std::max(1, min_range);
  return std::clamp(by_size, 1, threads_ * kRangesPerThread);
}

void WorkerPool::TakeRanges(uint32_t loop) {
  uint64_t w = next_.load(std::memory_order_acquire);
  while (LoopOf(w) == loop && NextOf(w) < RangesOf(w)) {
    if (!next_.compare_exchange_weak(w, w + 1, std::memory_order_acq_rel, std::memory_order_acquire)) continue;
    const int r = NextOf(w), ranges = RangesOf(w);
    const auto begin = static_cast<int>(static_cast<int64_t>(n_) * r / ranges);
    const auto end = static_cast<int>(static_cast<int64_t>(n_) * (r + 1) / ranges);
    if (begin < end) fn_(body_, r, begin, end);
    if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == ranges) done_.notify_one();
    w = next_.load(std::memory_order_acquire);
  }
}

void WorkerPool::Run(int n, int ranges, Fn fn, const void* body) {
  if (ranges <= 1 || workers_.empty()) {
    if (n > 0) fn(body, 0, 0, n);
    return;
  }
  fn_ = fn;
  body_ = body;
  n_ = n;
  done_.store(0, std::memory_order_relaxed);
  const uint32_t loop = LoopOf(next_.load(std::memory_order_relaxed)) + 1;
  next_.store(Word(loop, ranges, 0), std::memory_order_release);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  TakeRanges(loop);
  for (int d = done_.load(std::memory_order_acquire); d != ranges; d = done_.load(std::memory_order_acquire)) {
    AwaitChange(done_, d);
  }
}

void WorkerPool::Work() {
  uint32_t seen = 0;
  for (;;) {
    seen = AwaitChange(generation_, seen);
    if (stop_.load(std::memory_order_relaxed)) return;
    TakeRanges(LoopOf(next_.load(std::memory_order_acquire)));
  }
}

}  // namespace flotilla::world
