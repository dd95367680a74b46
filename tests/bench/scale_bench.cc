// The cost of robot processes on one host, size by size: every robot its own
// process, the chain scenario at 20x real time under hub discovery. Prints;
// asserts nothing. For each size N:
//   idle: the same swarm with almost no encounters (--encounter-rate 1e-4):
//     discovery, the cores the robot processes keep busy together and each
//     (their own utime + stime over a 10 s window), the world's;
//   at the scenario's rate: the link hop beyond its emulated delay (p50,
//     p99), beside ddsperf ping/pong at the rate each process received (run
//     right after it, in the same command), the cores busy, latches released
//     by timeout, link messages sent, delivered and dropped (their contact
//     gone before they were due), RSS per robot process.
//
//   build/default/tests/bench/scale_bench [--sizes 50,100,150,200,250] [--wall S] [--svg FILE] [--csv FILE]
//
// --svg draws the curve (discovery, idle CPU per process, hop p99 against N);
// deploy/figures.sh scale regenerates the README's copy.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "monitor/line_plot.h"
#include "tests/bench/swarm_runs.h"

namespace {

using flotilla::bench::Ddsperf;
using flotilla::bench::Num;
using flotilla::bench::Swarm;
using flotilla::bench::SwarmRun;

constexpr int kSwarmDomain = 46;
constexpr int kDdsperfDomain = 221;

struct Row {
  int n = 0;
  double idle_discovery_s = -1, idle_agents_cores = -1, idle_world_cores = -1;
  double discovery_s = -1, busy_cores = -1, world_cores = -1, rss_per_process_mib = -1;
  double hop50_us = -1, hop99_us = -1, ddsperf50_us = -1, ddsperf99_us = -1, rate_hz = -1;
  double timeout_releases = -1, sent = -1, delivered = -1, dropped = -1, wall_s = -1, yield = -1;
};

struct Args {
  std::vector<int> sizes = {50, 100, 150, 200, 250};
  double wall_s = 60;
  std::string svg, csv;
};

bool ParseArgs(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) return false;
    const std::string v = argv[++i];
    if (k == "--sizes") {
      a.sizes.clear();
      std::stringstream in(v);
      for (std::string n; std::getline(in, n, ',');) a.sizes.push_back(std::max(2, std::atoi(n.c_str())));
    } else if (k == "--wall") {
      a.wall_s = std::max(10.0, std::atof(v.c_str()));
    } else if (k == "--svg") {
      a.svg = v;
    } else if (k == "--csv") {
      a.csv = v;
    } else {
      return false;
    }
  }
  return !a.sizes.empty();
}

std::vector<std::string> SwarmArgs(int n) {
  return {"--modules", std::to_string(n), "--rtf",     "20",  "--domain", std::to_string(kSwarmDomain),
          "--no-record", "--discovery", "hub"};
}

// The swarm with almost nothing to do: what robot processes cost idle.
void Idle(Row& row) {
  std::vector<std::string> args = SwarmArgs(row.n);
  args.insert(args.end(), {"--encounter-rate", "0.0001"});
  const SwarmRun s = Swarm("idle" + std::to_string(row.n), args, 40 + row.n / 10.0, {}, 10);
  row.idle_discovery_s = Num(s.summary, {"world", "discovery_wall_s"});
  row.idle_agents_cores = s.agents_cores;
  row.idle_world_cores = s.world_cores;
}

// The scenario at its rate, then ddsperf at the rate each process received.
void Busy(Row& row, double wall_s) {
  const SwarmRun s = Swarm("busy" + std::to_string(row.n), SwarmArgs(row.n), wall_s, {}, 5);
  row.discovery_s = Num(s.summary, {"world", "discovery_wall_s"});
  row.busy_cores = s.agents_cores;
  row.world_cores = s.world_cores;
  row.rss_per_process_mib = s.agent_processes > 0 ? s.agents_rss_mib / s.agent_processes : -1;
  row.hop50_us = Num(s.summary, {"link", "hop_excess_wall_s", "p50"}) * 1e6;
  row.hop99_us = Num(s.summary, {"link", "hop_excess_wall_s", "p99"}) * 1e6;
  row.timeout_releases = Num(s.summary, {"world", "faults", "timeout_releases"});
  row.sent = Num(s.summary, {"link", "messages", "sent"});
  row.delivered = Num(s.summary, {"link", "messages", "delivered"});
  row.dropped = Num(s.summary, {"link", "messages", "dropped"});
  row.wall_s = Num(s.summary, {"world", "wall_s"});
  row.yield = Num(s.summary, {"world", "final_yield"});
  if (row.wall_s <= 0 || row.delivered <= 0) return;
  row.rate_hz = row.delivered / row.wall_s / row.n;
  const std::string hz = std::to_string(std::max(1, static_cast<int>(std::lround(row.rate_hz)))) + "Hz";
  std::tie(row.ddsperf50_us, row.ddsperf99_us) = Ddsperf(kDdsperfDomain, 10, hz).Finish();
}

void Print(const Row& r) {
  std::printf("%4d processes  idle: discovered in %5.2f s, robot processes %.3f cores (%.3f %% of a core each), "
              "world %.3f\n",
              r.n, r.idle_discovery_s, r.idle_agents_cores, 100 * r.idle_agents_cores / r.n, r.idle_world_cores);
  std::printf("                busy: discovered in %5.2f s, robot processes %.3f cores, world %.3f; RSS %.1f MiB a "
              "robot process; %.0f s wall, yield %.0f\n",
              r.discovery_s, r.busy_cores, r.world_cores, r.rss_per_process_mib, r.wall_s, r.yield);
  std::printf("                hop beyond the delay p50 %8.1f us  p99 %10.1f us;  ddsperf at %.2f Hz (a process's "
              "rate, at least 1 Hz) p50 %6.1f us  p99 %7.1f us  ->  p50 %.2fx ddsperf\n",
              r.hop50_us, r.hop99_us, r.rate_hz, r.ddsperf50_us, r.ddsperf99_us,
              r.ddsperf50_us > 0 ? r.hop50_us / r.ddsperf50_us : -1);
  std::printf("                link messages sent %.0f, delivered %.0f, dropped (contact gone) %.0f; latches "
              "released by timeout %.0f\n",
              r.sent, r.delivered, r.dropped, r.timeout_releases);
}

void WriteCsv(const std::string& path, const std::vector<Row>& rows) {
  std::ofstream out(path);
  out << "processes,idle_discovery_s,idle_cores_per_process,idle_world_cores,discovery_s,busy_cores,world_cores,"
         "rss_per_process_mib,hop_p50_us,hop_p99_us,ddsperf_p50_us,ddsperf_p99_us,timeout_releases,sent,delivered,"
         "dropped\n";
  for (const Row& r : rows) {
    out << r.n << ',' << r.idle_discovery_s << ',' << r.idle_agents_cores / r.n << ',' << r.idle_world_cores << ','
        << r.discovery_s << ',' << r.busy_cores << ',' << r.world_cores << ',' << r.rss_per_process_mib << ','
        << r.hop50_us << ',' << r.hop99_us << ',' << r.ddsperf50_us << ',' << r.ddsperf99_us << ','
        << r.timeout_releases << ',' << r.sent << ',' << r.delivered << ',' << r.dropped << '\n';
  }
}

void WriteSvg(const std::string& path, const std::vector<Row>& rows) {
  using flotilla::monitor::Panel;
  Panel discovery{"discovery (s)", {{"idle", {}}, {"at the scenario's rate", {}}}};
  Panel cpu{"idle CPU per robot process (% of a core)", {{"measured", {}}}};
  Panel hop{"link hop beyond the delay (ms)", {{"p50", {}}, {"p99", {}}, {"ddsperf p50", {}}}};
  for (const Row& r : rows) {
    const double n = r.n;
    discovery.series[0].points.emplace_back(n, r.idle_discovery_s);
    discovery.series[1].points.emplace_back(n, r.discovery_s);
    cpu.series[0].points.emplace_back(n, 100 * r.idle_agents_cores / r.n);
    hop.series[0].points.emplace_back(n, r.hop50_us / 1e3);
    hop.series[1].points.emplace_back(n, r.hop99_us / 1e3);
    hop.series[2].points.emplace_back(n, r.ddsperf50_us / 1e3);
  }
  std::ofstream(path) << flotilla::monitor::LinePlotSvg(
      "robot processes on one host (2 cores): the chain at 20x real time", "robot processes",
      {discovery, cpu, hop});
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (!ParseArgs(argc, argv, a)) {
    std::fprintf(stderr, "usage: scale_bench [--sizes 50,100,150,200,250] [--wall S] [--svg FILE] [--csv FILE]\n");
    return 2;
  }
  setvbuf(stdout, nullptr, _IOLBF, 0);
  setenv("CYCLONEDDS_URI", ("file://" + std::string(FLOTILLA_SOURCE_DIR) + "/deploy/cyclonedds.xml").c_str(), 1);
  std::printf("robot processes on one host: the chain at 20x real time, hub discovery, idle and at its rate\n");
  const auto [d50, d99] = Ddsperf(kDdsperfDomain, 5).Finish();
  std::printf("ddsperf ping/pong flat out on the quiet machine: p50 %.1f us  p99 %.1f us\n", d50, d99);
  std::vector<Row> rows;
  for (int n : a.sizes) {
    Row row;
    row.n = n;
    Idle(row);
    Busy(row, a.wall_s);
    Print(row);
    rows.push_back(row);
  }
  if (!a.csv.empty()) WriteCsv(a.csv, rows);
  if (!a.svg.empty()) WriteSvg(a.svg, rows);
  return 0;
}
