// The process swarm's figures. Prints; asserts nothing. Each figure is set
// beside a baseline measured in the same command (these machines are shared):
//   1. bus hop latency of a link message minus its emulated delay (p50,
//      p99) in swarms of 4, 24 and 50 robot processes, beside ddsperf's
//      one-way latency (ping/pong, same loopback configuration) flat out and
//      at the rate at which the swarm's processes received, run right after;
//   2. error of the emulated delay (const 1 s simulated) at arrival, at 10x,
//      100x and 400x, for 24 and 100 processes;
//   3. discovery time, CPU and memory of 24, 50 and 100 robot processes;
//   4. DDS Security's cost: discovery, hop latency and CPU, secure beside insecure;
//   5. the scaling mode: 1,000 robots in 10 processes of 100;
//   6. virtual time beside real time: the chain over a 1 s, lossy link, 24
//      processes, the same seeds: simulated seconds per wall second, the
//      delay error, whether two virtual-time runs of a seed agree, what a
//      round costs, and the agent level in process beside them.
//
//   build/default/tests/bench/swarm_bench [--quick | --security | --delay | --virtual [RUNS]]   (--quick:
//   skips 100 and 1,000; --security, --delay: section 4, 2 alone; --virtual: section 6 alone, RUNS seeds)
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/bench/swarm_runs.h"

namespace {

const std::string kSrc = FLOTILLA_SOURCE_DIR;
using flotilla::bench::Ddsperf;
using flotilla::bench::Num;
using flotilla::bench::Swarm;
using flotilla::bench::SwarmRun;

}  // namespace

// Section 2: the emulated delay's error at arrival in real time.
void DelayError(bool quick) {
  std::printf("2. error of the emulated delay (const 1 s simulated) at arrival, real time, by factor and size\n");
  for (int n : {24, 100}) {
    if (quick && n > 24) continue;
    for (int factor : {10, 100, 400}) {
      const SwarmRun s = Swarm("delay" + std::to_string(n) + "x" + std::to_string(factor),
                               {"--link-delay", "const:1", "--rtf", std::to_string(factor), "--modules",
                                std::to_string(n), "--domain", "45", "--no-record"},
                               n > 24 ? 40 : 20);
      const double e50 = Num(s.summary, {"link", "delay_error_sim_s", "p50"});
      const double e99 = Num(s.summary, {"link", "delay_error_sim_s", "p99"});
      std::printf("   %3d processes at %3dx: |arrival - intended| p50 %.4f s (%.0f us wall)   p99 %.4f s (%.0f us "
                  "wall) of 1 s   (%.0f messages)\n",
                  n, factor, e50, e50 / factor * 1e6, e99, e99 / factor * 1e6,
                  Num(s.summary, {"link", "messages", "delivered"}));
    }
  }
}

// The agent level in process on one thread: the same scenario and link,
// `runs` runs of 3000 encounters (at the scenario's one a second, about
// 3000 s simulated each); simulated seconds per wall second.
double AgentLevelRate(int runs) {
  const std::string cmd = std::string(FLOTILLA_BIN) + " sim " + kSrc +
                          "/deploy/scenarios/swarm_chain.textproto --level agents --runs " + std::to_string(runs) +
                          " --steps 3000 --seed 1 --link-delay const:1 --loss 0.2 --threads 1 --format json";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  if (pclose(p) != 0) return -1;
  const nlohmann::json j = nlohmann::json::parse(out, nullptr, false);
  if (j.is_discarded() || !j.contains("rulesets") || j["rulesets"].empty()) return -1;
  const double wall = j["rulesets"][0].value("seconds", 0.0);
  return wall > 0 ? runs * 3000.0 / wall : -1;
}

// Section 6: each seed run in real time at 100x and twice in virtual time,
// to the same simulated time limit; what the virtual-time rounds cost; the
// agent level in process beside them.
void VirtualBesideReal(int seeds) {
  std::printf("6. virtual time beside real time: the chain, 24 processes, link const:1 s, 20 %% loss, "
              "to 3000 s simulated, %d seeds\n", seeds);
  double real_rate = 0, virtual_rate = 0, real_err = 0;
  int alike = 0, n = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const std::vector<std::string> link = {"--link-delay", "const:1", "--loss",   "0.2",
                                           "--time-limit", "3000",    "--domain", "44",
                                           "--seed",       std::to_string(seed), "--no-record"};
    std::vector<std::string> real = link, virt = link;
    real.insert(real.end(), {"--rtf", "100"});
    virt.push_back("--virtual-time");
    const SwarmRun r = Swarm("real", real, 120);
    const SwarmRun v1 = Swarm("virtual", virt, 300);
    const SwarmRun v2 = Swarm("virtual", virt, 300);
    const double rr = Num(r.summary, {"world", "sim_s"}) / std::max(1e-9, Num(r.summary, {"world", "wall_s"}));
    const double vr = Num(v1.summary, {"world", "sim_s"}) / std::max(1e-9, Num(v1.summary, {"world", "wall_s"}));
    const double err = Num(r.summary, {"link", "delay_error_sim_s", "p99"});
    const bool same = !v1.history.empty() && v1.history == v2.history;
    std::printf("   seed %d: real time at 100x %6.1f simulated s a wall s (delay error p99 %.3f s of 1 s); virtual "
                "time %6.1f (%.2fx), its two runs %s\n",
                seed, rr, err, vr, vr / std::max(1e-9, rr), same ? "identical" : "DIFFERENT");
    std::printf("      its rounds: %.0f, %.1f processes and %.1f events a round, %.0f us of wall time a round (%.0f %% "
                "of the run's)\n",
                Num(v1.summary, {"world", "virtual_time", "rounds"}),
                Num(v1.summary, {"world", "virtual_time", "processes_per_round"}),
                Num(v1.summary, {"world", "virtual_time", "events_per_round"}),
                Num(v1.summary, {"world", "virtual_time", "wall_us_per_round"}),
                100 * Num(v1.summary, {"world", "virtual_time", "wall_in_rounds_s"}) /
                    std::max(1e-9, Num(v1.summary, {"world", "wall_s"})));
    real_rate += rr;
    virtual_rate += vr;
    real_err += err;
    alike += same;
    ++n;
  }
  if (n == 0) return;
  std::printf("   mean: real time %.1f, virtual time %.1f simulated s a wall s (%.2fx real time at 100x); delay error "
              "p99 %.3f s in real time, 0 in virtual time; %d of %d seeds gave identical virtual-time histories\n",
              real_rate / n, virtual_rate / n, virtual_rate / std::max(1e-9, real_rate), real_err / n, alike, n);
  const double agents = AgentLevelRate(20);
  std::printf("   the agent level in process, 1 thread, 20 runs: %.0f simulated s a wall s; virtual time is %.0fx "
              "slower\n",
              agents, agents / std::max(1e-9, virtual_rate / n));
}

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  const bool security_only = argc > 1 && std::string(argv[1]) == "--security";
  if (argc > 1 && std::string(argv[1]) == "--delay") {
    setvbuf(stdout, nullptr, _IOLBF, 0);
    setenv("CYCLONEDDS_URI", ("file://" + kSrc + "/deploy/cyclonedds.xml").c_str(), 1);
    DelayError(false);
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "--virtual") {
    setvbuf(stdout, nullptr, _IOLBF, 0);
    setenv("CYCLONEDDS_URI", ("file://" + kSrc + "/deploy/cyclonedds.xml").c_str(), 1);
    VirtualBesideReal(argc > 2 ? std::max(1, std::atoi(argv[2])) : 3);
    return 0;
  }
  setvbuf(stdout, nullptr, _IOLBF, 0);  // figures as they come
  setenv("CYCLONEDDS_URI", ("file://" + kSrc + "/deploy/cyclonedds.xml").c_str(), 1);

  if (!security_only) {
    std::printf("1. link hop latency beyond the emulated delay, beside ddsperf (one-way, same config)\n");
    const auto [dp50, dp99] = Ddsperf(42, 5).Finish();
    std::printf("   ddsperf ping/pong flat out, idle machine:   p50 %7.1f us   p99 %7.1f us\n", dp50, dp99);
    // An idle receiver wakes far more slowly than a busy one (this VM: ~40 us
    // at 500 Hz, ~175 us at 25 Hz), so each swarm is set beside ddsperf at the
    // rate at which that swarm's processes receive, running at the same time
    // on its own domain: same rate, same load. A first run finds the rate.
    struct HopCase {
      int robots;
      const char* discovery;
    };
    for (const HopCase& hc : {HopCase{4, "all"}, HopCase{24, "all"}, HopCase{50, "hub"}}) {
      if (quick && hc.robots > 24) continue;
      const int n = hc.robots;
      const std::vector<std::string> args = {"--modules", std::to_string(n), "--rtf", "400", "--domain", "44",
                                             "--discovery", hc.discovery};
      const double limit = n > 24 ? 30 : 14;
      const SwarmRun first = Swarm("rate" + std::to_string(n), args, limit);
      const double running = Num(first.summary, {"world", "wall_s"});
      const double rate = running > 0 ? Num(first.summary, {"link", "messages", "delivered"}) / running / n : -1;
      if (rate <= 0) {
        std::printf("   %2d robots: no message delivered\n", n);
        continue;
      }
      const std::string hz = std::to_string(std::max(1, static_cast<int>(std::lround(rate)))) + "Hz";
      std::unique_ptr<Ddsperf> beside;
      const SwarmRun s = Swarm("hop" + std::to_string(n), args, limit, [&] {
        beside = std::make_unique<Ddsperf>(221, std::max(3, static_cast<int>(running) - 1), hz);
      });
      const auto [rp50, rp99] = beside ? beside->Finish() : std::pair<double, double>(-1, -1);
      const double p50 = Num(s.summary, {"link", "hop_excess_wall_s", "p50"}) * 1e6;
      const double p99 = Num(s.summary, {"link", "hop_excess_wall_s", "p99"}) * 1e6;
      std::printf("   %2d robots, discovery %s (%5.0f messages, %.0f a second into each process):\n", n, hc.discovery,
                  Num(s.summary, {"link", "messages", "delivered"}), rate);
      std::printf("      write to delivery beyond the delay  p50 %7.1f us   p99 %7.1f us   (write to take p50 %.1f us;"
                  " %.0f arrived before their contact's notice, %.0f left to the main thread)\n",
                  p50, p99, Num(s.summary, {"link", "bus_hop_wall_s", "p50"}) * 1e6,
                  Num(s.summary, {"link", "messages", "early"}), Num(s.summary, {"link", "messages", "handoffs"}));
      std::printf("      ddsperf at %-6s beside it          p50 %7.1f us   p99 %7.1f us   ->  p50 = %.2fx ddsperf"
                  " (%.1fx ddsperf flat out on the idle machine)\n",
                  hz.c_str(), rp50, rp99, rp50 > 0 ? p50 / rp50 : -1, dp50 > 0 ? p50 / dp50 : -1);
    }

    DelayError(quick);

    std::printf("3. discovery, CPU and memory of N robot processes (+ world), 50x real time\n");
    std::vector<int> sizes = {24, 50};
    if (!quick) sizes.push_back(100);
    for (int n : sizes) {
      const SwarmRun s = Swarm("scale" + std::to_string(n),
                               {"--modules", std::to_string(n), "--rtf", "50", "--domain", std::to_string(46 + n % 3)},
                               n >= 100 ? 45 : 20);
      std::printf("   %3d processes: discovered in %6.2f s   CPU %5.1f %% of 2 cores   RSS %6.0f MiB   PSS %6.0f MiB"
                  "   (%s)\n",
                  n, Num(s.summary, {"world", "discovery_wall_s"}), s.cpu_busy * 100, s.rss_mib, s.pss_mib,
                  s.summary.contains("world") ? s.summary["world"]["end"].get<std::string>().c_str() : "no summary");
    }
  }

  std::printf("4. DDS Security's cost: 24 robots, 400x, the same run insecure and --secure (3 pairs, alternating)\n");
  {
    struct Sums {
      double discovery = 0, hop50 = 0, hop99 = 0, bus50 = 0, cpu = 0;
      int n = 0;
    } plain, secure;
    for (int pair = 0; pair < 3; ++pair) {
      for (bool sec : {false, true}) {
        std::vector<std::string> args = {"--rtf", "400", "--domain", "44", "--seed", std::to_string(pair + 1)};
        if (sec) args.push_back("--secure");
        const SwarmRun r = Swarm(sec ? "secure" : "plain", args, 14);
        if (!r.summary.contains("world")) continue;
        Sums& x = sec ? secure : plain;
        x.discovery += Num(r.summary, {"world", "discovery_wall_s"});
        x.hop50 += Num(r.summary, {"link", "hop_excess_wall_s", "p50"}) * 1e6;
        x.hop99 += Num(r.summary, {"link", "hop_excess_wall_s", "p99"}) * 1e6;
        x.bus50 += Num(r.summary, {"link", "bus_hop_wall_s", "p50"}) * 1e6;
        x.cpu += r.cpu_busy * 100;
        ++x.n;
      }
    }
    auto row = [](const char* what, const Sums& x, const Sums& base) {
      const double n = std::max(1, x.n), b = std::max(1, base.n);
      std::printf("   %-9s discovery %5.2f s (%.2fx)  hop beyond the delay p50 %7.1f us (%.2fx) p99 %8.1f us (%.2fx)"
                  "  write to take p50 %6.1f us (%.2fx)  CPU %5.1f %% (%.2fx)\n",
                  what, x.discovery / n, (x.discovery / n) / (base.discovery / b), x.hop50 / n,
                  (x.hop50 / n) / (base.hop50 / b), x.hop99 / n, (x.hop99 / n) / (base.hop99 / b), x.bus50 / n,
                  (x.bus50 / n) / (base.bus50 / b), x.cpu / n, (x.cpu / n) / (base.cpu / b));
    };
    row("insecure", plain, plain);
    row("secure", secure, plain);
  }

  if (!quick && !security_only) {
    std::printf("5. scaling mode: 1,000 robots in 10 processes of 100, 50x real time\n");
    const SwarmRun s = Swarm("k1000", {"--modules", "1000", "--robots-per-process", "100", "--rtf", "50", "--domain",
                                       "50", "--encounter-rate", "20"},
                             40);
    const nlohmann::json& w = s.summary.contains("world") ? s.summary["world"] : nlohmann::json();
    std::printf("   discovered in %.2f s; %.0f s simulated in %.1f s wall (%.1fx); %.0f encounters, %.0f contacts, "
                "%.0f links, yield %.0f; CPU %.1f %%; RSS %.0f MiB, PSS %.0f MiB (%.2f MiB a robot)\n",
                Num(w, {"discovery_wall_s"}), Num(w, {"sim_s"}), Num(w, {"wall_s"}),
                Num(w, {"sim_s"}) / std::max(1e-9, Num(w, {"wall_s"})), Num(w, {"encounters"}),
                Num(w, {"contacts"}), Num(w, {"links"}), Num(w, {"final_yield"}), s.cpu_busy * 100, s.rss_mib,
                s.pss_mib, s.pss_mib / 1000);
  }
  if (!security_only) VirtualBesideReal(quick ? 1 : 3);
  return 0;
}
