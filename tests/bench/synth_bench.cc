// Synthesis time and peak memory of RGS and Linchpin on random lattice trees
// of 10 to 10,000 modules. Each case runs in a child process so that its peak
// RSS is its own; times are the best of several repetitions, and are also
// given as a ratio to GS (Stage I alone) on the same tree in the same run,
// since these machines are shared and noisy.
//
//   build/default/tests/bench/synth_bench [--quick]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include "synth/random_tree.h"
#include "synth/synthesis.h"

namespace {

using flotilla::synth::Algorithm;

struct Figures {
  double seconds;
  long peak_kib;
  int rules;
};

// Runs one synthesis `reps` times in a child; returns its best time and peak RSS.
Figures Measure(int size, Algorithm algo, int smax, int reps) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const flotilla::synth::Target t = flotilla::synth::RandomTree(size, 1000 + size);
    flotilla::synth::SynthOptions o;
    o.algorithm = algo;
    o.smax = smax;
    double best = 1e30;
    int rules = 0;
    for (int r = 0; r < reps; ++r) {
      const auto start = std::chrono::steady_clock::now();
      auto s = flotilla::synth::Synthesize(t, o);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      rules = static_cast<int>(s->ruleset.rules().size());
    }
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    Figures f{best, ru.ru_maxrss, rules};
    if (write(fds[1], &f, sizeof f) != sizeof f) _exit(1);
    _exit(0);
  }
  close(fds[1]);
  Figures f{};
  if (read(fds[0], &f, sizeof f) != sizeof f) f = {};
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  std::printf("%8s %-9s %5s %11s %10s %8s %9s\n", "modules", "algorithm", "smax", "time", "x GS", "rules",
              "peak RSS");
  for (int size : {10, 100, 1000, 10000}) {
    const int reps = quick ? 1 : (size >= 10000 ? 3 : 10);
    const Figures gs = Measure(size, Algorithm::kGs, 2, reps);
    std::printf("%8d %-9s %5d %9.3f ms %10s %8d %6ld KiB\n", size, "gs", 2, gs.seconds * 1e3, "1.00", gs.rules,
                gs.peak_kib);
    for (auto [algo, name, smax] : {std::tuple{Algorithm::kRgs, "rgs", 2}, std::tuple{Algorithm::kRgs, "rgs", 4},
                                    std::tuple{Algorithm::kLinchpin, "linchpin", 1}}) {
      const Figures f = Measure(size, algo, smax, reps);
      std::printf("%8d %-9s %5d %9.3f ms %9.2fx %8d %6ld KiB\n", size, name, smax, f.seconds * 1e3,
                  f.seconds / gs.seconds, f.rules, f.peak_kib);
    }
  }
  return 0;
}
