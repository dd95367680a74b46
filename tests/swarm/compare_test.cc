// The same scenario run by the in-process agent level and by a swarm of
// processes over DDS gives statistically compatible assembly times:
// two-sample Kolmogorov-Smirnov on the simulated time to an assembly, 30
// process runs against 400 in-process runs, both seeded; to the maximum
// yield at zero link delay, and to the first chain over a delayed, lossy
// link. The processes run in virtual time, where one seed gives one run
// (though not the agent level's: see agent/PROTOCOL.md), so the outcome is
// the same every time. In real time the processes' times depend on the
// machine too (a stall of tens of wall milliseconds is seconds simulated at
// 150x): that comparison is a measurement (tests/bench/compare_bench),
// never a test.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "tests/swarm/assembly_times.h"
#include "world/yield_stats.h"

namespace flotilla {
namespace {

// `first`: the time to the first target (the process runs stop there);
// otherwise to the maximum yield.
// Two runs side by side, each on its own domain of `domains`.
void ExpectOneDistribution(const std::string& extra, const std::vector<int>& domains, const deploy::SimOverrides& link,
                           bool first) {
  const std::vector<double> t_in = testing::InProcessTimes(link, 400, first);
  ASSERT_EQ(t_in.size(), 400u);
  std::string why;
  const auto t_proc = testing::ProcessTimes(extra, domains, 30, first, &why);
  ASSERT_TRUE(t_proc) << why;
  const world::KsResult ks = world::KolmogorovSmirnov(t_in, *t_proc);
  const char* what = first ? "time to the first target" : "time to maximum yield";
  EXPECT_GT(ks.p_value, 0.01) << "D = " << ks.d << "; mean " << what << " " << testing::Mean(t_in)
                              << " s in process, " << testing::Mean(*t_proc) << " s as processes";
  std::printf("%s: in process %.0f s (400 runs), processes %.0f s (30 runs); KS D = %.3f, p = %.3f\n", what,
              testing::Mean(t_in), testing::Mean(*t_proc), ks.d, ks.p_value);
}

TEST(SwarmCompareTest, ProcessesInVirtualTimeAndInProcessAgreeOnAssemblyTime) {
  ExpectOneDistribution(" --virtual-time", {37, 44}, {}, false);
}

TEST(SwarmCompareTest, ProcessesInVirtualTimeAndInProcessAgreeOverADelayedLossyLink) {
  deploy::SimOverrides link;
  link.link_delay = "uniform:0.2,1";
  link.loss = 0.2;
  // To the first chain: at these delays about one run in 200 builds a wrong
  // structure (issue 17's subject) and never reaches the maximum yield.
  ExpectOneDistribution(" --virtual-time --link-delay uniform:0.2,1 --loss 0.2 --target-yield 1", {19, 45}, link, true);
}

}  // namespace
}  // namespace flotilla
