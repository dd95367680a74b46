#include "agent/link_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace flotilla::agent {
namespace {

double MeanOf(const DelaySpec& d, int n = 200000) {
  Rng rng(3);
  double s = 0;
  for (int i = 0; i < n; ++i) s += d.Draw(rng);
  return s / n;
}

TEST(DelayTest, ParsesEveryForm) {
  EXPECT_EQ(ParseDelay("0.25")->a, 0.25);
  EXPECT_EQ(ParseDelay("const:0.1")->kind, DelaySpec::Kind::kConstant);
  auto u = ParseDelay("uniform:0.05,0.2");
  ASSERT_TRUE(u.ok());
  EXPECT_DOUBLE_EQ(u->Mean(), 0.125);
  EXPECT_EQ(ParseDelay("normal:0.1,0.02")->b, 0.02);
  EXPECT_EQ(ParseDelay("exp:0.5")->kind, DelaySpec::Kind::kExponential);
}

TEST(DelayTest, RejectsBadForms) {
  for (const char* bad : {"fast", "uniform:0.2", "uniform:0.3,0.1", "normal:0.1,-1", "const:-1", "exp:x", "const:1s"}) {
    auto d = ParseDelay(bad);
    EXPECT_FALSE(d.ok()) << bad;
    if (!d.ok()) {
      EXPECT_NE(d.status().message().find(bad), std::string::npos) << d.status();
    }
  }
  EXPECT_EQ(ParseDelay("samples:/nonexistent").status().code(), Status::Code::kNotFound);
  // Not a number a link can wait for.
  for (const char* bad : {"const:nan", "const:inf", "uniform:0,inf", "normal:0.1,nan", "exp:-inf"}) {
    EXPECT_FALSE(ParseDelay(bad).ok()) << bad;
  }
}

TEST(DelayTest, SamplesFromAFile) {
  const std::string path = ::testing::TempDir() + "/delays.txt";
  std::ofstream(path) << "# measured hop delays\n0.1\n0.3  # slow one\n\n";
  auto d = ParseDelay("samples:" + path);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->samples.size(), 2u);
  EXPECT_NEAR(MeanOf(*d), 0.2, 0.005);
  std::ofstream(path) << "0.1\nabc\n";
  auto bad = ParseDelay("samples:" + path);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find(path + ":2:"), std::string::npos) << bad.status();
}

TEST(DelayTest, DistributionsHaveTheirMeans) {
  EXPECT_NEAR(MeanOf(*ParseDelay("uniform:0.1,0.3")), 0.2, 0.002);
  EXPECT_NEAR(MeanOf(*ParseDelay("normal:1,0.1")), 1.0, 0.002);
  EXPECT_NEAR(MeanOf(*ParseDelay("exp:0.5")), 0.5, 0.01);
  EXPECT_DOUBLE_EQ(MeanOf(*ParseDelay("const:0.7"), 10), 0.7);
}

TEST(LinkDirectionTest, LossDuplicationAndReordering) {
  LinkOptions o;
  o.delay = *ParseDelay("const:0.1");
  o.loss = 0.2;
  o.duplication = 0.2;
  o.reordering = 0.2;
  LinkDirection link;
  Rng rng(5);
  int lost = 0, doubled = 0, late = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const auto t = link.Send(i, o, rng);
    lost += t.empty();
    doubled += t.size() == 2;
    for (double a : t) late += a > i + 0.15;
  }
  EXPECT_NEAR(lost / double(n), 0.2, 0.01);
  EXPECT_NEAR(doubled / double(n), 0.8 * 0.2, 0.01);
  EXPECT_NEAR(late / double(n), 0.2 * (0.8 * 1.2), 0.01);  // 20 % of the copies sent
}

TEST(LinkDirectionTest, RateLimitQueues) {
  LinkOptions o;
  o.rate_hz = 10;  // one message per 0.1 s
  LinkDirection link;
  Rng rng(1);
  std::vector<double> arrivals;
  for (int i = 0; i < 5; ++i) arrivals.push_back(link.Send(0.0, o, rng).at(0));
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(arrivals[i], 0.1 * i, 1e-12);
  EXPECT_DOUBLE_EQ(link.Send(10.0, o, rng).at(0), 10.0);  // the queue drained meanwhile
}

}  // namespace
}  // namespace flotilla::agent
