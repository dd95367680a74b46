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
//      delay error, and whether two virtual-time runs of a seed agree.
//
//   build/default/tests/bench/swarm_bench [--quick | --security | --delay | --virtual [RUNS]]   (--quick:
//   skips 100 and 1,000; --security, --delay: section 4, 2 alone; --virtual: section 6 alone, RUNS seeds)
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "deploy/launch/process_group.h"
#include "world/yield_stats.h"

namespace {

namespace fs = std::filesystem;
using flotilla::deploy::ProcessGroup;

const std::string kBin = FLOTILLA_BIN;
const std::string kSrc = FLOTILLA_SOURCE_DIR;

struct CpuSample {
  unsigned long long busy = 0, total = 0;
};
CpuSample ReadCpu() {
  std::ifstream in("/proc/stat");
  std::string cpu;
  unsigned long long v[10] = {};
  in >> cpu;
  for (auto& x : v) in >> x;
  CpuSample s;
  for (int i = 0; i < 10; ++i) s.total += v[i];
  s.busy = s.total - v[3] - v[4];  // minus idle and iowait
  return s;
}

// Sum of Rss and Pss (MiB) over the pids of a run folder's processes.txt.
std::pair<double, double> Memory(const fs::path& dir) {
  std::ifstream in(dir / "processes.txt");
  std::string name;
  int pid;
  double rss = 0, pss = 0;
  while (in >> name >> pid) {
    std::ifstream sm("/proc/" + std::to_string(pid) + "/smaps_rollup");
    std::string key;
    double kb;
    std::string unit;
    while (sm >> key) {
      if (key == "Rss:" && sm >> kb >> unit) rss += kb / 1024;
      else if (key == "Pss:" && sm >> kb >> unit) pss += kb / 1024;
    }
  }
  return {rss, pss};
}

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return {};
  try {
    return nlohmann::json::parse(in);
  } catch (...) {
    return {};
  }
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// ddsperf ping/pong on `domain` for `seconds` (flat out, or at `rate`
// such as "27Hz"), started now; Finish() waits for it and gives its one-way
// latency (it prints RTT/2): the median over its seconds of p50 and p99, us.
class Ddsperf {
 public:
  Ddsperf(int domain, int seconds, const std::string& rate = "")
      : dir_(fs::temp_directory_path() /
             ("flotilla-bench-ddsperf-" + std::to_string(getpid()) + "-" + std::to_string(domain))),
        seconds_(seconds) {
    fs::create_directories(dir_);
    (void)g_.Spawn("pong", {"/usr/bin/ddsperf", "-i", std::to_string(domain), "-D", std::to_string(seconds + 2), "pong"},
                   (dir_ / "pong.log").string());
    std::vector<std::string> ping = {"/usr/bin/ddsperf", "-i", std::to_string(domain), "-D", std::to_string(seconds),
                                     "ping"};
    if (!rate.empty()) ping.push_back(rate);
    ping.push_back("waitset");
    (void)g_.Spawn("ping", ping, (dir_ / "ping.log").string());
  }
  std::pair<double, double> Finish() {
    g_.WaitAll(seconds_ + 5);
    const std::string text = Slurp(dir_ / "ping.log");
    std::vector<double> p50, p99;
    const std::regex line(R"(50% ([0-9.]+)us 90% [0-9.]+us 99% ([0-9.]+)us)");
    for (std::sregex_iterator it(text.begin(), text.end(), line), end; it != end; ++it) {
      p50.push_back(std::stod((*it)[1]));
      p99.push_back(std::stod((*it)[2]));
    }
    fs::remove_all(dir_);
    if (p50.size() > 1) {  // the first second includes discovery
      p50.erase(p50.begin());
      p99.erase(p99.begin());
    }
    if (p50.empty()) return {-1, -1};
    return {flotilla::world::Quantile(p50, 0.5), flotilla::world::Quantile(p99, 0.5)};
  }

 private:
  fs::path dir_;
  int seconds_;
  ProcessGroup g_;
};

struct SwarmRun {
  nlohmann::json summary;
  std::string history;   // history.pb's bytes
  double cpu_busy = -1;  // fraction of all cores while running
  double rss_mib = 0, pss_mib = 0;
};

// A run of `scenario` with `args`, stopped after `wall_s`; CPU and memory are
// sampled over the middle of the running phase.
SwarmRun Swarm(const std::string& tag, const std::vector<std::string>& args, double wall_s,
               const std::function<void()>& on_clock = {}) {
  const fs::path dir = fs::temp_directory_path() / ("flotilla-bench-" + tag + "-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::string> argv = {kBin, "run", kSrc + "/deploy/scenarios/swarm_chain.textproto", "--out", dir.string(),
                                   "--wall-limit", std::to_string(wall_s)};
  argv.insert(argv.end(), args.begin(), args.end());
  ProcessGroup g;
  SwarmRun r;
  if (!g.Spawn("flotilla run", argv, (dir / "launcher.log").string()).ok()) return r;
  // Until the clock runs, then a window of CPU and a memory sample.
  const auto start = std::chrono::steady_clock::now();
  while (Slurp(dir / "world.log").find("clock starts") == std::string::npos &&
         std::chrono::steady_clock::now() - start < std::chrono::duration<double>(wall_s)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (on_clock) on_clock();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const CpuSample a = ReadCpu();
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const CpuSample b = ReadCpu();
  if (b.total > a.total) r.cpu_busy = static_cast<double>(b.busy - a.busy) / static_cast<double>(b.total - a.total);
  std::tie(r.rss_mib, r.pss_mib) = Memory(dir);
  g.WaitAll(wall_s + 60);
  r.summary = ReadJson(dir / "summary.json");
  r.history = Slurp(dir / "history.pb");
  fs::remove_all(dir);
  return r;
}

double Num(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return -1;
    p = &(*p)[k];
  }
  return p->is_number() ? p->get<double>() : -1;
}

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

// Section 6: each seed run in real time at 100x and twice in virtual time,
// to the same simulated time limit.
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
