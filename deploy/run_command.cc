#include "deploy/run_command.h"

#include <google/protobuf/text_format.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "deploy/atomic_file.h"
#include "deploy/domain_lease.h"
#include "deploy/exit_code.h"
#include "deploy/interrupt.h"
#include "deploy/process_group.h"
#include "deploy/run_plan.h"
#include "deploy/textproto.h"
#include "idl/bus.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {

namespace fs = std::filesystem;

CLI::App* AddRunCommand(CLI::App& app, RunArgs& a) {
  CLI::App* cmd = app.add_subcommand("run", "Run a scenario as a swarm of processes over Cyclone DDS");
  SimOverrides& o = a.overrides;
  cmd->add_option("scenario", a.scenario_path, "Scenario file (.textproto); flags override its fields")->required();
  cmd->add_option("--out", a.out_dir, "Run folder (default runs/<scenario>-<date>-<time>)");
  cmd->add_option("--modules", o.modules, "Robots in the swarm");
  cmd->add_option("--seed", o.seed, "Seed of the world's encounters and the robots' draws");
  cmd->add_option("--algo", o.algorithm, "Synthesize with this algorithm (singleton, linchpin, gs, rgs)");
  cmd->add_option("--smax", o.smax, "S_max for gs and rgs");
  cmd->add_option("--rtf", o.real_time_factor, "Real-time factor: simulated seconds per wall second");
  cmd->add_option("--robots-per-process", o.robots_per_process, "Robots hosted by each agent process (scaling mode if > 1)");
  cmd->add_option("--domain", o.domain_id, "DDS domain id (default: a free one in 100..199 is leased)");
  cmd->add_option("--discovery", o.discovery, "all (every process finds every other), hub (only the world; O(N)) or auto (hub above 32 processes)");
  cmd->add_option("--target-yield", o.target_yield, "Stop at this yield (default: the most the living robots allow)");
  cmd->add_option("--time-limit", o.time_limit_s, "Stop after this many simulated seconds");
  cmd->add_option("--wall-limit", a.wall_limit_s, "Stop after this many wall seconds");
  cmd->add_option("--encounter-rate", o.encounter_rate_hz, "Encounters per simulated second, whole swarm");
  cmd->add_option("--link-delay", o.link_delay, "Per-hop delay: S, const:S, uniform:LO,HI, normal:M,SD, exp:M, samples:FILE");
  cmd->add_option("--loss", o.loss, "Probability a link message is lost");
  cmd->add_option("--retry", o.retry_s, "Retransmission interval, simulated seconds");
  cmd->add_option("--latch-timeout", o.latch_timeout_s, "Simulated seconds a contact may wait for both robots");
  cmd->add_option("--dds-config", a.dds_config, "Cyclone DDS configuration (default: cyclonedds.xml beside flotilla)");
  cmd->add_option("--process-log-level", a.log_level, "Log level of the world and agent processes")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  cmd->add_option("--format", a.format, "What to print at the end")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  return cmd;
}

namespace {

fs::path SelfDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : exe.parent_path();
}

std::string Stamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}

std::string Slug(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
  return out.empty() ? "run" : out;
}

std::optional<nlohmann::json> ReadJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  try {
    return nlohmann::json::parse(in);
  } catch (...) {
    return std::nullopt;
  }
}

// 12345 s, 1.25 s, 3.4 ms, 25 us: seconds in the unit that reads best.
std::string Secs(double s) {
  char buf[32];
  const double a = std::abs(s);
  if (a >= 100) {
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  } else if (a >= 1) {
    std::snprintf(buf, sizeof buf, "%.2f s", s);
  } else if (a >= 1e-3) {
    std::snprintf(buf, sizeof buf, "%.2f ms", s * 1e3);
  } else {
    std::snprintf(buf, sizeof buf, "%.0f us", s * 1e6);
  }
  return buf;
}

constexpr int kSpawnWave = 10;       // agent processes started together
constexpr int kSpawnPauseMs = 300;  // between waves

int ExitForWorld(int world_code) {
  switch (world_code) {
    case kExitDone:
    case kExitRunFailed:
    case kExitInterrupted:
    case kExitSwarmFailed: return world_code;
    default: return kExitSwarmFailed;
  }
}

const char* OutcomeName(int code) {
  switch (code) {
    case kExitDone: return "target yield reached";
    case kExitRunFailed: return "stop condition not met (time limit) or run failed";
    case kExitInterrupted: return "interrupted";
    case kExitSwarmFailed: return "swarm failed (not discovered, or a process failed)";
  }
  return "unknown";
}

// Watches the world's status on the bus (for the progress line) and asks it to stop.
class Observer {
 public:
  static std::optional<Observer> Open(uint32_t domain) {
    auto pp = bus::Participant::Create(domain);
    if (!pp.ok()) return std::nullopt;
    Observer o(std::move(pp).value());
    auto r = o.pp_.Reader(bus::Topic::kWorldStatus, {});
    auto w = o.pp_.Writer(bus::Topic::kRunControl, {});
    auto pr = o.pp_.Reader(bus::Topic::kPose, {});
    if (!r.ok() || !w.ok() || !pr.ok()) return std::nullopt;
    o.status_r_ = std::move(r).value();
    o.control_w_ = std::move(w).value();
    o.pose_r_ = std::move(pr).value();
    return o;
  }
  // Poses a spatial world published: how many, of how many robots.
  uint64_t pose_samples() const { return pose_samples_; }
  size_t pose_robots() const { return pose_robots_.size(); }
  // The newest world status, if any came.
  std::optional<flotilla_dds_WorldStatus> Poll() {
    std::optional<flotilla_dds_WorldStatus> last;
    bus::TakeAll<flotilla_dds_WorldStatus>(status_r_.get(), [&](const flotilla_dds_WorldStatus& s,
                                                                const dds_sample_info_t& info) {
      if (info.valid_data) last = s;
    });
    bus::TakeAll<flotilla_dds_Pose>(pose_r_.get(), [&](const flotilla_dds_Pose& p, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      ++pose_samples_;
      pose_robots_.insert(p.robot);
    });
    return last;
  }
  void Stop(uint32_t run_id) {
    flotilla_dds_RunControl c{};
    c.run_id = run_id;
    c.command = 1;
    c.reason = 3;
    dds_write(control_w_.get(), &c);
  }

 private:
  explicit Observer(bus::Participant pp) : pp_(std::move(pp)) {}
  bus::Participant pp_;
  bus::Entity status_r_, control_w_, pose_r_;
  uint64_t pose_samples_ = 0;
  std::set<uint32_t> pose_robots_;
};

}  // namespace

int RunRun(const RunArgs& a, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla run: " << s.message() << "\n";
    return ExitCodeFor(s);
  };
  auto setup = LoadSimSetup(a.scenario_path, a.overrides);
  if (!setup.ok()) return fail(setup.status());
  const SimSetup& s = *setup;
  const fs::path dir_self = SelfDir();
  const fs::path world_bin = dir_self / "flotilla-world", agent_bin = dir_self / "flotilla-agent";
  for (const fs::path& p : {world_bin, agent_bin}) {
    if (access(p.c_str(), X_OK) != 0) return fail(Status::NotFound(p.string() + " is missing: build every target"));
  }
  const fs::path dds_config = a.dds_config.empty() ? dir_self / "cyclonedds.xml" : fs::path(a.dds_config);
  if (!fs::exists(dds_config)) return fail(Status::NotFound(dds_config.string() + ": no such DDS configuration"));

  // The run folder: fresh, or empty.
  const std::string name = s.name.empty() ? fs::path(a.scenario_path).stem().string() : s.name;
  const fs::path run_dir = fs::absolute(a.out_dir.empty() ? fs::path("runs") / (Slug(name) + "-" + Stamp()) : fs::path(a.out_dir));
  std::error_code ec;
  if (fs::exists(run_dir / "plan.textproto") || fs::exists(run_dir / "summary.json")) {
    return fail(Status::FailedPrecondition(run_dir.string() + " already holds a run: give another --out"));
  }
  fs::create_directories(run_dir, ec);
  if (ec) return fail(Status::Unavailable("cannot create " + run_dir.string() + ": " + ec.message()));

  // A domain of its own.
  std::optional<DomainLease> lease;
  uint32_t domain = s.swarm.domain_id;
  if (domain == 0) {
    auto l = DomainLease::Acquire();
    if (!l.ok()) return fail(l.status());
    lease.emplace(std::move(l).value());
    domain = lease->id();
  }
  const uint32_t run_id = static_cast<uint32_t>((static_cast<uint64_t>(std::time(nullptr)) * 2654435761u) ^
                                                static_cast<uint64_t>(getpid())) | 1u;
  const pb::RunPlan plan = MakeRunPlan(s, run_id, domain, run_dir.string());
  std::string plan_text;
  google::protobuf::TextFormat::PrintToString(plan, &plan_text);
  const fs::path plan_path = run_dir / "plan.textproto";
  if (Status st = WriteFileAtomically(plan_path.string(),
                                      "# The resolved plan of this run (idl/flotilla.proto RunPlan), from " +
                                          a.scenario_path + "\n" + plan_text);
      !st.ok()) {
    return fail(st);
  }
  const int k = s.swarm.robots_per_process;
  const int hosts = (s.agent.modules + k - 1) / k;
  const int max_yield = s.agent.modules / s.target.size();

  // Every process, and the observer, on the shipped loopback configuration.
  setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(dds_config).string()).c_str(), 1);
  // Hub discovery (large swarms): unicast only, the world the one peer every
  // process knows; agents never discover each other, so discovery is O(N),
  // not O(N^2), and every link message goes through the world's relay.
  const bool hub = s.swarm.hub;
  std::vector<std::string> world_dds, agent_dds;
  if (hub) {
    const int port = 7400 + 250 * static_cast<int>(domain) + 10;  // DDSI 9.6.1: unicast meta port of index 0
    auto config = [&](const std::string& discovery) {
      return std::string("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<CycloneDDS xmlns=\"https://cdds.io/config\">\n"
                         "  <Domain Id=\"any\">\n    <General>\n      <Interfaces><NetworkInterface name=\"lo\"/></Interfaces>\n"
                         "      <AllowMulticast>false</AllowMulticast>\n    </General>\n    <Discovery>") +
             discovery + "</Discovery>\n  </Domain>\n</CycloneDDS>\n";
    };
    const fs::path wcfg = run_dir / "dds-world.xml", acfg = run_dir / "dds-agent.xml";
    if (Status st = WriteFileAtomically(wcfg.string(), config("<ParticipantIndex>0</ParticipantIndex>")); !st.ok()) return fail(st);
    if (Status st = WriteFileAtomically(acfg.string(), config("<ParticipantIndex>none</ParticipantIndex><Peers><Peer Address=\"127.0.0.1:" +
                                                             std::to_string(port) + "\"/></Peers>"));
        !st.ok()) {
      return fail(st);
    }
    world_dds = {"--dds-config", wcfg.string()};
    agent_dds = {"--dds-config", acfg.string()};
    setenv("CYCLONEDDS_URI", ("file://" + acfg.string()).c_str(), 1);
  }
  InterruptWatcher interrupt;
  auto observer = Observer::Open(domain);
  if (!observer) return fail(Status::Unavailable("cannot join DDS domain " + std::to_string(domain)));

  out << "flotilla run: " << s.agent.modules << " robots (" << s.target.size() << "-module target, yield up to "
      << max_yield << ") in " << hosts << " agent process" << (hosts == 1 ? "" : "es") << " + world, domain "
      << domain << ", " << s.swarm.real_time_factor << "x real time" << (hub ? ", hub discovery" : "") << "\n"
      << "  run folder " << run_dir.string() << "\n";
  out.flush();

  ProcessGroup group;
  const auto started = std::chrono::steady_clock::now();
  auto spawn = [&](const std::string& nm, std::vector<std::string> argv) -> Status {
    auto r = group.Spawn(nm, argv, (run_dir / (nm + ".log")).string());
    return r.ok() ? Status::Ok() : r.status();
  };
  {
    std::vector<std::string> argv = {world_bin.string(), "--plan", plan_path.string(), "--log-level", a.log_level};
    argv.insert(argv.end(), world_dds.begin(), world_dds.end());
    if (Status st = spawn("world", argv); !st.ok()) return fail(st);
  }
  for (int h = 0; h < hosts; ++h) {
    // Large swarms start in waves: discovery is O(N^2) packets, and a burst
    // overflows socket buffers, after which retransmissions pin the CPU.
    if (h > 0 && h % kSpawnWave == 0 && hosts > kSpawnWave) {
      std::this_thread::sleep_for(std::chrono::milliseconds(kSpawnPauseMs));
    }
    std::vector<std::string> argv = {agent_bin.string(), "--plan",      plan_path.string(), "--host",
                                     std::to_string(h),  "--log-level", a.log_level};
    argv.insert(argv.end(), agent_dds.begin(), agent_dds.end());
    if (Status st = spawn("agent-" + std::to_string(h), argv); !st.ok()) {
      group.SignalAll(SIGKILL);
      return fail(st);
    }
  }

  // Which process is which, for whoever wants to look (or to kill one).
  {
    std::string pids;
    for (const ProcessGroup::Child& c : group.children()) pids += c.name + " " + std::to_string(c.pid) + "\n";
    if (Status st = WriteFileAtomically((run_dir / "processes.txt").string(), pids); !st.ok()) {
      spdlog::warn("{}", st.message());
    }
  }

  // Watch: progress, interrupts, the world's end, early deaths.
  const bool tty = isatty(STDOUT_FILENO) != 0;
  bool stop_sent = false;
  std::optional<std::chrono::steady_clock::time_point> stop_at;
  uint32_t last_yield = UINT32_MAX;
  auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(); };
  std::vector<std::string> early;  // processes that ended before the world
  bool clock_ran = false, startup_failed = false;
  for (;;) {
    for (int i : group.Reap()) {
      const ProcessGroup::Child& c = group.children()[i];
      // An agent ends by itself only when the world's clock stops (exit 0).
      if (i != 0 && !group.children()[0].exited && (c.signal != 0 || c.exit_code != kExitDone)) {
        early.push_back(c.name);
        spdlog::warn("{} ended early ({})", c.name,
                     c.signal ? std::string("signal ") + strsignal(c.signal) : "exit " + std::to_string(c.exit_code));
        // Before the clock runs the world would wait for it until the
        // discovery timeout: the swarm cannot start, so say so now.
        if (!clock_ran && !stop_sent) {
          err << "flotilla run: " << c.name << " failed before the run started; see "
              << (run_dir / (c.name + ".log")).string() << "\n";
          startup_failed = true;
          observer->Stop(run_id);
          group.Signal(0, SIGTERM);
          stop_sent = true;
          stop_at = std::chrono::steady_clock::now();
        }
      }
    }
    if (group.children()[0].exited) break;
    if (auto st = observer->Poll()) {
      if (st->state >= 1) clock_ran = true;
      if (tty) {
        out << "\r  t " << Secs(static_cast<double>(st->sim_time_ns) * 1e-9) << "  yield "
            << st->yield << "/" << st->max_yield << "  robots " << (st->state == 0 ? st->robots_discovered : st->robots_alive)
            << "/" << st->robots_expected << (st->state == 0 ? " discovered" : " alive") << "  links " << st->links
            << "  wall " << static_cast<int>(wall()) << " s   " << std::flush;
      } else if (st->state == 1 && st->yield != last_yield) {
        out << "  t " << Secs(static_cast<double>(st->sim_time_ns) * 1e-9) << "  yield " << st->yield
            << "/" << st->max_yield << "  robots alive " << st->robots_alive << "/" << st->robots_expected
            << "  links " << st->links << "\n"
            << std::flush;
      }
      last_yield = st->yield;
    }
    const bool want_stop = interrupt.interrupted().load() || (a.wall_limit_s > 0 && wall() > a.wall_limit_s);
    if (want_stop && !stop_sent) {
      observer->Stop(run_id);
      group.Signal(0, SIGTERM);
      stop_sent = true;
      stop_at = std::chrono::steady_clock::now();
    }
    if (stop_at && std::chrono::steady_clock::now() - *stop_at > std::chrono::seconds(10)) {
      group.Signal(0, SIGKILL);  // a world that does not stop
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (tty) out << "\n";
  // The world stopped the clock; the agents follow. Those that do not are stopped.
  if (!group.WaitAll(10)) {
    group.SignalAll(SIGTERM);
    if (!group.WaitAll(3)) group.SignalAll(SIGKILL);
    group.WaitAll(5);
  }
  const ProcessGroup::Child& w = group.children()[0];
  int code = w.signal ? kExitSwarmFailed : ExitForWorld(w.exit_code);
  if (interrupt.interrupted().load() && code != kExitDone) code = kExitInterrupted;
  if (startup_failed) code = kExitSwarmFailed;

  // The summary: the world's report, the processes, the link figures pooled over hosts.
  nlohmann::json sum;
  sum["scenario"] = a.scenario_path;
  sum["name"] = name;
  sum["run_dir"] = run_dir.string();
  sum["domain_id"] = domain;
  sum["run_id"] = run_id;
  sum["robots"] = s.agent.modules;
  sum["agent_processes"] = hosts;
  sum["discovery"] = hub ? "hub" : "all";
  sum["robots_per_process"] = k;
  sum["real_time_factor"] = s.swarm.real_time_factor;
  sum["exit_code"] = code;
  sum["outcome"] = OutcomeName(code);
  sum["wall_s"] = wall();
  if (auto wj = ReadJson(run_dir / "world.json")) sum["world"] = *wj;
  std::vector<double> hop, err_s, bus_hop;
  uint64_t sent = 0, delivered = 0, dropped = 0, early_msgs = 0, handoffs = 0;
  nlohmann::json procs = nlohmann::json::array();
  for (size_t i = 0; i < group.children().size(); ++i) {
    const ProcessGroup::Child& c = group.children()[i];
    procs.push_back({{"name", c.name}, {"pid", c.pid}, {"exit_code", c.exit_code}, {"signal", c.signal}});
    if (i == 0) continue;
    if (auto aj = ReadJson(run_dir / (c.name + ".json")); aj && aj->is_object()) {
      // What a process wrote is read defensively: the summary must come out.
      try {
        for (double v : aj->value("hop_excess_samples_s", std::vector<double>())) hop.push_back(v);
        for (double v : aj->value("delay_error_samples_s", std::vector<double>())) err_s.push_back(v);
        for (double v : aj->value("bus_hop_samples_s", std::vector<double>())) bus_hop.push_back(v);
        const nlohmann::json m = aj->value("messages", nlohmann::json::object());
        early_msgs += m.value("early", uint64_t{0});
        handoffs += m.value("handoffs", uint64_t{0});
        sent += m.value("sent", uint64_t{0});
        delivered += m.value("delivered", uint64_t{0});
        dropped += m.value("dropped", uint64_t{0});
      } catch (const nlohmann::json::exception& e) {
        spdlog::warn("{}.json: {}", c.name, e.what());
      }
    }
  }
  sum["processes"] = procs;
  sum["ended_early"] = early;
  nlohmann::json link;
  link["messages"] = {{"sent", sent},   {"delivered", delivered}, {"dropped", dropped},
                      {"early", early_msgs}, {"handoffs", handoffs}};
  if (!hop.empty()) {
    link["hop_excess_wall_s"] = {{"p50", world::Quantile(hop, 0.5)}, {"p99", world::Quantile(hop, 0.99)}};
    link["bus_hop_wall_s"] = {{"p50", world::Quantile(bus_hop, 0.5)}, {"p99", world::Quantile(bus_hop, 0.99)}};
    link["delay_error_sim_s"] = {{"p50", world::Quantile(err_s, 0.5)}, {"p99", world::Quantile(err_s, 0.99)}};
  }
  sum["link"] = link;
  sum["poses"] = {{"samples", observer->pose_samples()}, {"robots", observer->pose_robots()}};
  if (Status st = WriteFileAtomically((run_dir / "summary.json").string(), sum.dump(2) + "\n"); !st.ok()) {
    err << "flotilla run: " << st.message() << "\n";
  }

  if (a.format == "json") {
    out << sum.dump(2) << "\n";
    return code;
  }
  out << "flotilla run: " << OutcomeName(code) << " (exit " << code << ")\n";
  if (sum.contains("world") && sum["world"].is_object() && sum["world"].contains("faults")) {
    const nlohmann::json& wj = sum["world"];
    out << "  yield " << wj["final_yield"] << "/" << wj["target_yield"] << " at "
        << Secs(wj["sim_s"].get<double>()) << " simulated, " << static_cast<int>(wall())
        << " s wall (robots discovered in " << Secs(wj["discovery_wall_s"].get<double>()) << ")\n"
        << "  encounters " << wj["encounters"] << ", contacts " << wj["contacts"] << ", links " << wj["links"]
        << ", unlinks " << wj["unlinks"] << ", rule applications " << wj["applications"] << "\n"
        << "  faults: wrong structures " << wj["faults"]["wrong_structures"] << ", bonds lost "
        << wj["faults"]["bonds_lost"] << ", label resets " << wj["faults"]["label_resets"] << ", timeout releases "
        << wj["faults"]["timeout_releases"]
        << ", stale firings " << wj["faults"]["stale_firings"] << "\n";
    if (!wj["dead_robots"].empty()) out << "  robots lost: " << wj["dead_robots"].dump() << "\n";
  }
  if (link.contains("hop_excess_wall_s")) {
    out << "  link: " << delivered << " messages delivered; bus hop beyond the emulated delay p50 "
        << Secs(link["hop_excess_wall_s"]["p50"].get<double>()) << ", p99 "
        << Secs(link["hop_excess_wall_s"]["p99"].get<double>()) << " (wall)\n";
  }
  if (!early.empty()) out << "  ended early: " << nlohmann::json(early).dump() << "\n";
  out << "  history " << (run_dir / "history.pb").string() << " (flotilla check), summary "
      << (run_dir / "summary.json").string() << "\n";
  return code;
}

}  // namespace flotilla::deploy
