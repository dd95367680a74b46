// Processes in real time against the in-process agent level: the simulated
// time to the maximum yield of 8 robots building chains of four at zero link
// delay, as 400 seeded agent-level runs and as N process runs at each
// real-time factor, with their means and the two-sample Kolmogorov-Smirnov
// test. Beside them, the processes in virtual time (where a run is a
// function of its seed) in the same command: what the machine adds in real
// time is the difference. A measurement, not a test: in real time a stall
// of the machine is simulated time for the robots.
//
//   compare_bench [--runs N] [--rtf F,F,...] [--domain D]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "tests/swarm/assembly_times.h"
#include "world/yield_stats.h"

int main(int argc, char** argv) {
  int runs = 30, domain = 42;
  std::vector<std::string> factors = {"150", "300"};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--runs")) runs = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--domain")) domain = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--rtf")) {
      factors.clear();
      std::stringstream s(argv[i + 1]);
      for (std::string f; std::getline(s, f, ',');) factors.push_back(f);
    }
  }
  const std::vector<double> in = flotilla::testing::InProcessTimes({}, 400, false);
  std::printf("time to the maximum yield, 8 robots, zero delay: agent level %.0f s (%zu runs)\n",
              flotilla::testing::Mean(in), in.size());
  std::vector<std::pair<std::string, std::string>> modes = {{"virtual time", " --virtual-time --no-record"}};
  for (const std::string& f : factors) modes.push_back({f + "x real time", " --rtf " + f + " --no-record"});
  std::printf("%-16s %10s %8s %8s %8s\n", "processes", "mean (s)", "ratio", "KS D", "KS p");
  for (const auto& [name, extra] : modes) {
    std::string why;
    const auto t = flotilla::testing::ProcessTimes(extra, {domain}, runs, false, &why);
    if (!t) {
      std::printf("%-16s %s\n", name.c_str(), why.c_str());
      continue;
    }
    const flotilla::world::KsResult ks = flotilla::world::KolmogorovSmirnov(in, *t);
    std::printf("%-16s %10.0f %8.2f %8.3f %8.3f\n", name.c_str(), flotilla::testing::Mean(*t),
                flotilla::testing::Mean(*t) / flotilla::testing::Mean(in), ks.d, ks.p_value);
  }
  return 0;
}
