// A swarm over three hosts (network namespaces with an sshd each, the lab of
// tests/swarm/netns_lab.h), through the real ssh launcher. Prints; asserts
// nothing. Root only.
//   1. ddsperf ping (host b) against pong (host c): the bus's own one-way
//      latency between two namespaces, flat out and at 10 Hz, before and
//      after the swarms (the baseline, in the same command);
//   2. 150 robot processes, 50 a host: discovery time, the yield, the hop
//      of a link message on the bus (every one relayed by the world on
//      host a: two crossings) beside it;
//   3. the same swarm with its world on host b (the launcher, and its
//      observer, on a): discovery and the hop against 2's, as ratios;
//   4. the scaling mode: 3,000 robots in 30 processes of 100, 10 a host.
//
//   5. (--thousand) 1,000 robot processes over four hosts, 250 a host, the
//      chain at 20x real time: discovery, the yield, the hops, the
//      timeouts, and what each host's processes cost.
//
//   build/default/tests/bench/hosts_bench [--quick]   (--quick: 48 processes, 600 robots)
//   build/default/tests/bench/hosts_bench --thousand [--per-host N]
#include <cstdio>
#include <regex>
#include <string>
#include <vector>

#include "tests/swarm/netns_lab.h"

namespace {

using namespace flotilla::swarm_testing;

double Num(const nlohmann::json& j, const std::vector<std::string>& path) {
  const nlohmann::json* at = &j;
  for (const std::string& k : path) {
    if (!at->is_object() || !at->contains(k)) return -1;
    at = &(*at)[k];
  }
  return at->is_number() ? at->get<double>() : -1;
}

// The median of ddsperf's per-second p50s of one-way latency (it prints
// RTT/2) between hosts 1 and 2, flat out or at `rate` ("10Hz": an idle
// receiver, as a swarm's processes are, wakes more slowly).
double DdsperfOneWayUs(const NetnsLab& lab, int domain, const std::string& rate = "") {
  for (int i : {1, 2}) {
    std::ofstream(lab.dir() / ("ddsperf-" + std::to_string(i) + ".xml"))
        << "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface address=\"" << lab.address(i)
        << "\"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto"
           "</ParticipantIndex><Peers><Peer Address=\""
        << lab.address(1) << "\"/><Peer Address=\"" << lab.address(2) << "\"/></Peers></Discovery></Domain></CycloneDDS>";
  }
  auto env = [&](int i) {
    return "env CYCLONEDDS_URI=file://" + (lab.dir() / ("ddsperf-" + std::to_string(i) + ".xml")).string() +
           " /usr/bin/ddsperf -i " + std::to_string(domain) + " ";
  };
  const std::string pong = lab.In(2, env(2) + "-D 14 pong") + " >/dev/null 2>&1 &";
  Shell(pong);
  const Outcome ping = Shell("sleep 1; " + lab.In(1, env(1) + "-D 10 ping " + rate));
  std::vector<double> p50;
  const std::regex re(R"( 50% ([0-9.]+)us)");
  std::istringstream in(ping.output);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, re)) p50.push_back(std::stod(m[1]));
  }
  Shell("sleep 4");  // pong's own end
  if (p50.size() < 3) return -1;
  p50.erase(p50.begin());  // discovery's second
  std::sort(p50.begin(), p50.end());
  return p50[p50.size() / 2];
}

nlohmann::json Swarm(const NetnsLab& lab, const std::string& name, const std::vector<std::string>& args,
                     const std::string& world_host = "") {
  const fs::path hosts = lab.WriteHosts("hosts.textproto", fs::path(kBin).parent_path().string(), world_host);
  const fs::path dir = FreshDir("hosts-bench-" + name);
  const Outcome o = Shell(lab.In(0, kBin + " run " + kSrc + "/deploy/scenarios/swarm_chain.textproto --hosts " +
                                        hosts.string() + " --out " + dir.string() + " --no-record" + Join(args)));
  nlohmann::json sum;
  try {
    sum = ReadJson(dir / "summary.json");
  } catch (...) {
    std::printf("   %s: no summary (exit %d)\n%s\n", name.c_str(), o.code, o.output.c_str());
    return sum;
  }
  if (o.code != 0 && o.code != 1) std::printf("   %s: exit %d\n%s\n", name.c_str(), o.code, o.output.c_str());
  fs::remove_all(dir);
  return sum;
}

// 5: four hosts of `per_host` robot processes each, the launcher and the
// world on host a, 20x real time; the encounter rate grows with the swarm
// (each robot meets others as often as in the 24-robot demo).
int Thousand(int per_host) {
  NetnsLab lab(4);
  if (!lab.ok()) {
    std::printf("hosts_bench: no lab: %s\n", lab.error().c_str());
    return 2;
  }
  const int processes = 4 * per_host;
  std::printf("ddsperf one-way latency between hosts b and c: %.1f us flat out, %.1f us at 10 Hz\n",
              DdsperfOneWayUs(lab, 9), DdsperfOneWayUs(lab, 9, "10Hz"));
  std::printf("%d robot processes over 4 hosts (%d a host), the chain, 20x real time, target yield 2\n", processes,
              per_host);
  const std::string rate = std::to_string(processes / 24.0);
  const nlohmann::json s =
      Swarm(lab, "thousand",
            {"--modules", std::to_string(processes), "--rtf", "20", "--encounter-rate", rate, "--target-yield", "2",
             "--time-limit", "20000", "--wall-limit", "900", "--discovery-timeout", "600", "--domain", "9"});
  if (s.is_null()) return 1;
  std::printf("   exit %.0f; discovered in %.1f s; yield %.0f in %.0f s simulated (%.1f s wall after discovery)\n",
              Num(s, {"exit_code"}), Num(s, {"world", "discovery_wall_s"}), Num(s, {"world", "final_yield"}),
              Num(s, {"world", "sim_s"}), Num(s, {"world", "wall_s"}));
  std::printf("   link messages: %.0f sent, %.0f delivered, %.0f dropped (contact gone); latches released by timeout "
              "%.0f\n",
              Num(s, {"link", "messages", "sent"}), Num(s, {"link", "messages", "delivered"}),
              Num(s, {"link", "messages", "dropped"}), Num(s, {"world", "faults", "timeout_releases"}));
  std::printf("   a link message's hop beyond its delay (wall): p50 %.0f us, p99 %.0f us\n",
              Num(s, {"link", "hop_excess_wall_s", "p50"}) * 1e6, Num(s, {"link", "hop_excess_wall_s", "p99"}) * 1e6);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  if (auto why = NetnsLab::Unavailable()) {
    std::printf("hosts_bench: %s\n", why->c_str());
    return 2;
  }
  if (argc > 1 && std::string(argv[1]) == "--thousand") {
    return Thousand(argc > 3 && std::string(argv[2]) == "--per-host" ? std::stoi(argv[3]) : 250);
  }
  NetnsLab lab(3);
  if (!lab.ok()) {
    std::printf("hosts_bench: no lab: %s\n", lab.error().c_str());
    return 2;
  }
  std::printf("1. ddsperf one-way latency between hosts b and c (p50, median of its seconds)\n");
  const double before = DdsperfOneWayUs(lab, 9), before_idle = DdsperfOneWayUs(lab, 9, "10Hz");
  std::printf("   before the swarms: %.1f us flat out, %.1f us at 10 Hz\n", before, before_idle);

  const int processes = quick ? 48 : 150;
  std::printf("2. %d robot processes over 3 hosts (%d a host), the chain, 100x real time\n", processes, processes / 3);
  const std::vector<std::string> chain = {"--modules", std::to_string(processes), "--rtf", "100", "--time-limit",
                                          "3000", "--retry", "5", "--latch-timeout", "300", "--domain", "9"};
  const nlohmann::json s = Swarm(lab, "p", chain);
  if (!s.is_null()) {
    const double bus50 = Num(s, {"link", "bus_hop_wall_s", "p50"}) * 1e6, bus99 = Num(s, {"link", "bus_hop_wall_s", "p99"}) * 1e6;
    std::printf("   exit %.0f; discovered in %.2f s; yield %.0f of %.0f in %.0f s simulated (%.1f s wall); "
                "%.0f link messages\n",
                Num(s, {"exit_code"}), Num(s, {"world", "discovery_wall_s"}), Num(s, {"world", "final_yield"}),
                Num(s, {"world", "max_yield"}), Num(s, {"world", "sim_s"}), Num(s, {"world", "wall_s"}),
                Num(s, {"link", "messages", "delivered"}));
    std::printf("   a link message's bus hop (relayed by the world: two crossings): p50 %.0f us, p99 %.0f us; "
                "p50 %.1fx ddsperf's one-way flat out, %.1fx at 10 Hz\n",
                bus50, bus99, bus50 / before, bus50 / before_idle);
  }

  std::printf("3. the same with the world on host b\n");
  const nlohmann::json b = Swarm(lab, "b", chain, "b");
  if (!s.is_null() && !b.is_null()) {
    const double bus50 = Num(b, {"link", "bus_hop_wall_s", "p50"}) * 1e6;
    std::printf("   exit %.0f; discovered in %.2f s (%.2fx 2's); yield %.0f of %.0f in %.0f s simulated; bus hop p50 "
                "%.0f us (%.2fx 2's)\n",
                Num(b, {"exit_code"}), Num(b, {"world", "discovery_wall_s"}),
                Num(b, {"world", "discovery_wall_s"}) / Num(s, {"world", "discovery_wall_s"}),
                Num(b, {"world", "final_yield"}), Num(b, {"world", "max_yield"}), Num(b, {"world", "sim_s"}), bus50,
                bus50 / (Num(s, {"link", "bus_hop_wall_s", "p50"}) * 1e6));
  }

  const int robots = quick ? 600 : 3000;
  std::printf("4. scaling mode: %d robots in %d processes of 100 over 3 hosts, 50x real time\n", robots, robots / 100);
  const nlohmann::json k = Swarm(lab, "k", {"--modules", std::to_string(robots), "--robots-per-process", "100", "--rtf",
                                            "50", "--encounter-rate", "20", "--time-limit", "2000", "--domain", "9"});
  if (!k.is_null()) {
    std::printf("   exit %.0f; discovered in %.2f s; %.0f encounters, %.0f contacts, %.0f links, yield %.0f in %.0f s "
                "simulated (%.1f s wall); bus hop p50 %.0f us\n",
                Num(k, {"exit_code"}), Num(k, {"world", "discovery_wall_s"}), Num(k, {"world", "encounters"}),
                Num(k, {"world", "contacts"}), Num(k, {"world", "links"}), Num(k, {"world", "final_yield"}),
                Num(k, {"world", "sim_s"}), Num(k, {"world", "wall_s"}), Num(k, {"link", "bus_hop_wall_s", "p50"}) * 1e6);
  }
  const double after = DdsperfOneWayUs(lab, 9), after_idle = DdsperfOneWayUs(lab, 9, "10Hz");
  std::printf("1. ddsperf one-way after the swarms: %.1f us flat out, %.1f us at 10 Hz\n", after, after_idle);
  return 0;
}
