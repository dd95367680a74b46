#include "tests/bench/swarm_runs.h"

#include <unistd.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "world/yield_stats.h"

namespace flotilla::bench {

namespace fs = std::filesystem;

namespace {

const std::string kBin = FLOTILLA_BIN;
const std::string kSrc = FLOTILLA_SOURCE_DIR;

struct Process {
  std::string name;
  int pid;
};

std::vector<Process> Processes(const fs::path& dir) {
  // name pid [host]: a process on another host is not this machine's to read.
  std::ifstream in(dir / "processes.txt");
  std::vector<Process> out;
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    Process p;
    std::string host;
    if (fields >> p.name >> p.pid && !(fields >> host)) out.push_back(p);
  }
  return out;
}

// utime + stime of `pid`, in seconds (0 once it is gone).
double CpuSeconds(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t close = text.rfind(')');  // the command may hold spaces
  if (close == std::string::npos) return 0;
  std::istringstream rest(text.substr(close + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

}  // namespace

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

std::pair<double, double> Memory(const fs::path& dir, bool agents_only) {
  double rss = 0, pss = 0;
  for (const Process& p : Processes(dir)) {
    if (agents_only && p.name.rfind("agent-", 0) != 0) continue;
    std::ifstream sm("/proc/" + std::to_string(p.pid) + "/smaps_rollup");
    std::string key, unit;
    double kb;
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

double Num(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return -1;
    p = &(*p)[k];
  }
  return p->is_number() ? p->get<double>() : -1;
}

Ddsperf::Ddsperf(int domain, int seconds, const std::string& rate)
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

std::pair<double, double> Ddsperf::Finish() {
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
  return {world::Quantile(p50, 0.5), world::Quantile(p99, 0.5)};
}

SwarmRun Swarm(const std::string& tag, const std::vector<std::string>& args, double wall_s,
               const std::function<void()>& on_clock, double window_s, const std::string& scenario) {
  const fs::path dir = fs::temp_directory_path() / ("flotilla-bench-" + tag + "-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::string> argv = {kBin, "run", kSrc + "/" + scenario, "--out", dir.string(), "--wall-limit",
                                   std::to_string(wall_s)};
  argv.insert(argv.end(), args.begin(), args.end());
  deploy::ProcessGroup g;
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
  const std::vector<Process> procs = Processes(dir);
  auto cpu_of = [&](bool agents) {
    double s = 0;
    for (const Process& p : procs) {
      if ((p.name.rfind("agent-", 0) == 0) == agents && (agents || p.name == "world")) s += CpuSeconds(p.pid);
    }
    return s;
  };
  const CpuSample a = ReadCpu();
  const double agents_a = cpu_of(true), world_a = cpu_of(false);
  const auto window_start = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(window_s));
  const CpuSample b = ReadCpu();
  const double agents_b = cpu_of(true), world_b = cpu_of(false);
  const double window = std::chrono::duration<double>(std::chrono::steady_clock::now() - window_start).count();
  if (b.total > a.total) r.cpu_busy = static_cast<double>(b.busy - a.busy) / static_cast<double>(b.total - a.total);
  r.agents_cores = (agents_b - agents_a) / window;
  r.world_cores = (world_b - world_a) / window;
  for (const Process& p : procs) r.agent_processes += p.name.rfind("agent-", 0) == 0;
  std::tie(r.rss_mib, r.pss_mib) = Memory(dir);
  r.agents_rss_mib = Memory(dir, true).first;
  g.WaitAll(wall_s + 60);
  r.summary = ReadJson(dir / "summary.json");
  r.history = Slurp(dir / "history.pb");
  fs::remove_all(dir);
  return r;
}

}  // namespace flotilla::bench
