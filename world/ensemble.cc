#include "world/ensemble.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

namespace flotilla::world {

Ensemble RunEnsemble(const synth::Ruleset& rules, const synth::Target& target, const MicroOptions& micro,
                     const EnsembleOptions& o, const std::atomic<bool>* stop, const Progress& progress) {
  return RunEnsemble(
      [&](uint64_t i) { return RunMicroscopic(rules, target, micro, o.seed, i, stop); }, o, stop, progress);
}

namespace {

int Cores(const EnsembleOptions& o) {
  return std::max(1, o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency()));
}

}  // namespace

int RunsAtOnce(const EnsembleOptions& o) { return std::max(1, std::min(o.runs, Cores(o))); }

int ThreadsPerRun(const EnsembleOptions& o) { return std::max(1, Cores(o) / RunsAtOnce(o)); }

Ensemble RunEnsemble(const RunFunction& run, const EnsembleOptions& o, const std::atomic<bool>* stop,
                     const Progress& progress) {
  const int threads = RunsAtOnce(o);
  std::vector<std::optional<RunResult>> slots(o.runs);
  std::atomic<int> next{0}, done{0};
  std::mutex mu;
  std::condition_variable cv;
  auto worker = [&] {
    for (int i; (i = next.fetch_add(1)) < o.runs;) {
      if (stop && stop->load()) break;
      RunResult r = run(static_cast<uint64_t>(i));
      if (!r.interrupted) slots[i] = std::move(r);
      done.fetch_add(1);
      cv.notify_one();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  {
    std::unique_lock lock(mu);
    while (done.load() < o.runs && !(stop && stop->load())) {
      cv.wait_for(lock, std::chrono::milliseconds(100));
      if (progress) progress(done.load(), o.runs);
    }
  }
  for (std::thread& t : pool) t.join();
  if (progress) progress(done.load(), o.runs);

  Ensemble e;
  e.requested = o.runs;
  for (auto& s : slots) {
    if (s) e.runs.push_back(std::move(*s));
  }
  e.interrupted = static_cast<int>(e.runs.size()) < o.runs;
  return e;
}

}  // namespace flotilla::world
