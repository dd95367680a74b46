#include "deploy/report/run_summary.h"

#include "deploy/report/delay_honesty.h"

#include <filesystem>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>

#include "deploy/io/exit_code.h"
#include "deploy/io/history_io.h"
#include "deploy/io/run_plan.h"
#include "deploy/report/recording_history_io.h"
#include "monitor/mcap_reader.h"
#include "monitor/recording_history.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {

namespace fs = std::filesystem;

namespace {

std::optional<nlohmann::json> ReadJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  try {
    return nlohmann::json::parse(in);
  } catch (...) {
    return std::nullopt;
  }
}

// What the recording holds, read back as any reader would; and the
// history from it when the world wrote none.
nlohmann::json RecordingSummary(const RunFacts& f) {
  nlohmann::json j;
  j["path"] = f.recording.string();
  auto r = monitor::McapReader::Open(f.recording.string());
  if (!r.ok()) {
    j["error"] = r.status().message();
    return j;
  }
  const monitor::McapIntegrity& in = (*r)->integrity();
  j["complete"] = in.complete;
  j["bytes"] = in.file_bytes;
  if (!in.complete) {
    j["lost"] = {{"bytes", in.bytes_lost}, {"chunks", in.chunks_dropped}, {"what", in.what}};
  }
  nlohmann::json counts = nlohmann::json::object();
  for (const auto& [id, n] : (*r)->statistics().channel_message_counts) {
    if (auto c = (*r)->channels().find(id); c != (*r)->channels().end()) counts[c->second.topic] = n;
  }
  j["messages"] = counts;
  j["message_count"] = (*r)->statistics().message_count;
  const fs::path history = f.run_dir / "history.pb";
  if (!fs::exists(history)) {
    auto plan = monitor::PlanOfRecording(**r);
    auto loaded = plan.ok() ? CheckRunPlan(*plan, SourceMap(f.recording.string(), nullptr, nullptr))
                            : StatusOr<LoadedPlan>(plan.status());
    if (loaded.ok()) {
      auto h = monitor::HistoryFromRecording(**r, loaded->ruleset.ruleset, loaded->ruleset.target,
                                             static_cast<int>(loaded->proto.modules()), loaded->interventions,
                                             LiveInterventionReader(*loaded));
      if (h.ok() && WriteHistoryFile(history.string(), loaded->proto.ruleset(), {HistoryRun{0, *h}}).ok()) {
        j["history_from_recording"] = true;
      }
    }
  }
  return j;
}

}  // namespace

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

int ExitForWorld(int world_code) {
  switch (world_code) {
    case kExitDone:
    case kExitRunFailed:
    case kExitInterrupted:
    case kExitSwarmFailed:
    case kExitTargetLowered:
    case kExitNotWritten: return world_code;
    default: return kExitSwarmFailed;
  }
}

const char* OutcomeName(int code) {
  switch (code) {
    case kExitDone: return "target yield reached";
    case kExitRunFailed: return "stop condition not met (time limit) or run failed";
    case kExitInterrupted: return "interrupted";
    case kExitSwarmFailed: return "swarm failed (not discovered, or a process failed)";
    case kExitWorldDied: return "the world died mid-run";
    case kExitTargetLowered: return "a lowered target yield reached (robots were lost)";
    case kExitNotWritten: return "the run's results could not all be written to its folder";
  }
  return "unknown";
}

namespace {

// Every agent process's report (agent-K.json), summed: hop samples, link
// messages, controller counters and latch events, samples refused.
struct AgentTotals {
  std::vector<double> hop, err_s, bus_hop;
  uint64_t sent = 0, delivered = 0, dropped = 0, early = 0, handoffs = 0, relayed = 0, measured = 0, late = 0;
  std::map<std::string, uint64_t> controller, latches, refused;

  void Add(const nlohmann::json& aj) {
    for (double v : aj.value("hop_excess_samples_s", std::vector<double>())) hop.push_back(v);
    for (double v : aj.value("delay_error_samples_s", std::vector<double>())) err_s.push_back(v);
    for (double v : aj.value("bus_hop_samples_s", std::vector<double>())) bus_hop.push_back(v);
    const nlohmann::json m = aj.value("messages", nlohmann::json::object());
    early += m.value("early", uint64_t{0});
    handoffs += m.value("handoffs", uint64_t{0});
    sent += m.value("sent", uint64_t{0});
    delivered += m.value("delivered", uint64_t{0});
    dropped += m.value("dropped", uint64_t{0});
    relayed += m.value("relayed", uint64_t{0});
    measured += m.value("measured", uint64_t{0});
    late += m.value("late", uint64_t{0});
    if (aj.contains("controller") && aj["controller"].is_object()) {
      for (const auto& [k, n] : aj["controller"].items()) {
        if (n.is_number_unsigned()) controller[k] += n.get<uint64_t>();
      }
    }
    for (const char* k : {"contacts", "releases", "halves"}) latches[k] += aj.value(k, uint64_t{0});
    if (aj.contains("rejected") && aj["rejected"].is_object()) {
      for (const auto& [why, n] : aj["rejected"].items()) refused[why] += n.get<uint64_t>();
    }
  }
};

// Every process's end, and the agents' reports read defensively (the
// summary must come out whatever a process left).
// The processes that ended early, but for those an intervention killed
// (every robot of theirs in world.json's killed_robots): those were meant to.
std::vector<std::string> WithoutKilled(const std::vector<std::string>& early, const nlohmann::json& world,
                                       int robots_per_process) {
  std::set<int> killed;
  for (const nlohmann::json& r : world.value("killed_robots", nlohmann::json::array())) {
    if (r.is_number_integer()) killed.insert(r.get<int>());
  }
  std::vector<std::string> out;
  for (const std::string& name : early) {
    const int h = name.rfind("agent-", 0) == 0 ? std::atoi(name.c_str() + 6) : -1;
    if (h < 0 || !killed.count(h * std::max(1, robots_per_process))) out.push_back(name);
  }
  return out;
}

nlohmann::json ProcessesOf(const RunFacts& f, AgentTotals& totals) {
  nlohmann::json procs = nlohmann::json::array();
  std::set<std::string> counted;
  for (const ProcessEnd& c : f.processes) {
    nlohmann::json pj = {{"name", c.name}, {"pid", c.pid}, {"exit_code", c.exit_code}, {"signal", c.signal}};
    if (!c.host.empty()) pj["host"] = c.host;
    procs.push_back(pj);
    // A process started again writes the one agent-K.json: count it once.
    if (c.name.rfind("agent-", 0) != 0 || !counted.insert(c.name).second) continue;
    auto aj = ReadJson(f.run_dir / (c.name + ".json"));
    if (!aj || !aj->is_object()) continue;
    try {
      totals.Add(*aj);
    } catch (const nlohmann::json::exception& e) {
      spdlog::warn("{}.json: {}", c.name, e.what());
    }
  }
  return procs;
}

// The link: messages, hops beyond the emulated delay, the delay error and
// whether the factor kept it honest (deploy/report/delay_honesty.h).
nlohmann::json LinkOf(const RunFacts& f, AgentTotals& t) {  // the samples reordered (quantiles)
  nlohmann::json link;
  link["messages"] = {{"sent", t.sent},         {"delivered", t.delivered}, {"dropped", t.dropped},
                      {"early", t.early},       {"handoffs", t.handoffs},   {"relayed", t.relayed}};
  if (!t.hop.empty()) {
    link["hop_excess_wall_s"] = {{"p50", world::Quantile(t.hop, 0.5)}, {"p99", world::Quantile(t.hop, 0.99)}};
    link["bus_hop_wall_s"] = {{"p50", world::Quantile(t.bus_hop, 0.5)}, {"p99", world::Quantile(t.bus_hop, 0.99)}};
    link["delay_error_sim_s"] = {{"p50", world::Quantile(t.err_s, 0.5)}, {"p99", world::Quantile(t.err_s, 0.99)}};
  }
  link["delay_sim_s"] = {{"smallest", f.smallest_delay_s}, {"mean", f.mean_delay_s}};
  // Late hops: the bus and the machine adding more than the bound to a
  // delay, in wall time (a factor aside: the machine fell behind).
  if (!f.virtual_time && t.measured > 0) {
    const double share = static_cast<double>(t.late) / static_cast<double>(t.measured);
    link["late_hops"] = {{"bound_wall_s", f.late_hop_s}, {"late", t.late}, {"measured", t.measured},
                         {"share", share}, {"honest", share <= run_defaults::kLateShare}};
  }
  if (f.virtual_time) {
    // Every message arrives at the time its sender chose, by construction.
    link["delay_error_sim_s"] = {{"p50", 0.0}, {"p99", 0.0}};
    link["delay_honest"] = true;
  } else if (!t.err_s.empty() && f.smallest_delay_s > 0) {
    const double p99 = world::Quantile(t.err_s, 0.99);
    link["delay_honest"] = p99 <= kDelayErrorShare * f.smallest_delay_s;
    if (auto w = DelayWarning(f.real_time_factor, f.smallest_delay_s, p99, true)) link["delay_warning"] = *w;
  }
  return link;
}

}  // namespace

nlohmann::json Summarize(const RunFacts& f) {
  nlohmann::json sum;
  sum["scenario"] = f.scenario_path;
  sum["name"] = f.name;
  sum["run_dir"] = f.run_dir.string();
  sum["domain_id"] = f.domain;
  sum["run_id"] = f.run_id;
  sum["robots"] = f.robots;
  sum["agent_processes"] = f.hosts;
  sum["discovery"] = f.hub ? "hub" : "all";
  sum["robots_per_process"] = f.robots_per_process;
  sum["real_time_factor"] = f.real_time_factor;
  sum["exit_code"] = f.exit_code;
  sum["outcome"] = OutcomeName(f.exit_code);
  sum["wall_s"] = f.wall_s;
  if (!f.dashboard_url.empty()) sum["dashboard"] = f.dashboard_url;
  if (auto wj = ReadJson(f.run_dir / "world.json")) sum["world"] = *wj;
  // Samples refused on the bus, by who refused them and why.
  nlohmann::json rejected = nlohmann::json::object();
  if (sum.contains("world") && sum["world"].is_object() && sum["world"].contains("rejected")) {
    rejected["world"] = sum["world"]["rejected"];
  }
  AgentTotals totals;
  sum["processes"] = ProcessesOf(f, totals);
  if (!f.machines.is_null()) sum["hosts"] = f.machines;
  rejected["agents"] = totals.refused;
  sum["rejected"] = rejected;
  sum["ended_early"] = WithoutKilled(f.early, sum.value("world", nlohmann::json::object()), f.robots_per_process);
  nlohmann::json agents = {{"controller", totals.controller}};
  for (const auto& [k, n] : totals.latches) agents[k] = n;
  sum["agents"] = agents;
  sum["time"] = f.virtual_time ? "virtual" : "real";
  sum["protocol"] = f.locked ? "locked" : "plain";
  sum["link"] = LinkOf(f, totals);
  sum["poses"] = {{"samples", f.pose_samples}, {"robots", f.pose_robots}};
  if (!f.recording.empty()) sum["recording"] = RecordingSummary(f);
  return sum;
}

namespace {

// Virtual time's cost: what a round carried and what it took.
void ReportRounds(const nlohmann::json& vt, double wall, std::ostream& out) {
  const double in_rounds = vt.value("wall_in_rounds_s", 0.0);
  out << fmt::format("  virtual time: {} rounds, {:.1f} processes and {:.1f} events a round, {:.0f} us of wall time "
                     "a round ({:.0f} % of the run's)\n",
                     vt.value("rounds", 0), vt.value("processes_per_round", 0.0), vt.value("events_per_round", 0.0),
                     vt.value("wall_us_per_round", 0.0), 100 * in_rounds / std::max(1e-9, wall));
}

// The world's account: the yield, the counts, the faults, the robots lost
// and back, the processes started again, a lowered target.
void ReportWorld(const nlohmann::json& wj, double wall, std::ostream& out) {
  const int target = wj.value("target_yield", 0), most = wj.value("max_yield", 0);
  out << "  yield " << wj["final_yield"] << "/" << target << (most > target ? " (max " + std::to_string(most) + ")" : "")
      << " at " << Secs(wj["sim_s"].get<double>()) << " simulated, " << static_cast<int>(wall)
      << " s wall (robots discovered in " << Secs(wj["discovery_wall_s"].get<double>()) << ")\n"
      << "  encounters " << wj["encounters"] << ", contacts " << wj["contacts"] << ", links " << wj["links"]
      << ", unlinks " << wj["unlinks"] << ", rule applications " << wj["applications"] << "\n"
      << "  faults: wrong structures " << wj["faults"]["wrong_structures"] << ", bonds lost "
      << wj["faults"]["bonds_lost"] << ", label resets " << wj["faults"]["label_resets"] << ", timeout releases "
      << wj["faults"]["timeout_releases"] << ", stale firings " << wj["faults"]["stale_firings"] << "\n";
  if (wj.contains("virtual_time")) ReportRounds(wj["virtual_time"], wall, out);
  for (const nlohmann::json& x : wj.value("interventions", nlohmann::json::array())) {
    out << "  intervention at " << Secs(x.value("t", 0.0)) << ": " << x.value("what", std::string()) << "\n";
  }
  // A robot given up for dead (perhaps more than once) is lost if it did
  // not come back as often; otherwise it is back.
  std::map<int, int> away;
  for (const nlohmann::json& r : wj["dead_robots"]) ++away[r.get<int>()];
  const nlohmann::json killed = wj.value("killed_robots", nlohmann::json::array());
  for (const nlohmann::json& r : killed) --away[r.get<int>()];
  if (!killed.empty()) out << "  robots killed by interventions: " << killed.dump() << "\n";
  std::set<int> returned;
  for (const nlohmann::json& r : wj["revived_robots"]) {
    --away[r.get<int>()];
    returned.insert(r.get<int>());
  }
  std::vector<int> lost, back;
  for (const auto& [robot, n] : away) {
    if (n > 0) lost.push_back(robot);
    else if (returned.count(robot)) back.push_back(robot);
  }
  if (!lost.empty()) out << "  robots lost: " << nlohmann::json(lost).dump() << "\n";
  // Back in the same process: it lived, and only its lease lapsed (its
  // process stopped or starved by a busy machine, or its host cut off).
  if (!back.empty()) {
    out << "  robots given up for dead that came back (a lease missed, not a death: their process lived): "
        << nlohmann::json(back).dump() << "\n";
  }
  if (wj.value("restarted_processes", 0) > 0) {
    out << "  agent processes started again (their robots fresh): " << wj["restarted_processes"] << "\n";
  }
  if (wj.value("target_lowered", false)) {
    out << "  the target yield was lowered to " << wj["target_yield"] << " (what the living robots allowed)\n";
  }
}

// Samples refused, the link's hops and delay errors, the transactions.
void ReportBus(const nlohmann::json& sum, std::ostream& out) {
  if (sum.contains("rejected")) {
    auto total = [&](const char* who) {
      uint64_t n = 0;
      const nlohmann::json& r = sum["rejected"];
      if (!r.contains(who) || !r[who].is_object()) return n;
      for (const nlohmann::json& v : r[who]) n += v.is_number_unsigned() ? v.get<uint64_t>() : 0;
      return n;
    };
    const uint64_t world = total("world"), agents = total("agents");
    if (world + agents > 0) {
      out << "  samples refused on the bus: " << world << " by the world, " << agents
          << " by the agents (summary.json \"rejected\")\n";
    }
  }
  const nlohmann::json& link = sum["link"];
  if (link.contains("hop_excess_wall_s")) {
    out << "  link: " << link["messages"]["delivered"] << " messages delivered; bus hop beyond the emulated delay p50 "
        << Secs(link["hop_excess_wall_s"]["p50"].get<double>()) << ", p99 "
        << Secs(link["hop_excess_wall_s"]["p99"].get<double>()) << " (wall)\n";
  }
  if (sum.value("time", "real") == "virtual") {
    out << "  virtual time: every link delay exact (the world granted time round by round)\n";
  } else if (link.contains("delay_error_sim_s") && link["delay_sim_s"].value("smallest", 0.0) > 0) {
    out << "  link delay error (simulated): p50 " << Secs(link["delay_error_sim_s"]["p50"].get<double>()) << ", p99 "
        << Secs(link["delay_error_sim_s"]["p99"].get<double>()) << ", of delays from "
        << Secs(link["delay_sim_s"]["smallest"].get<double>()) << " (mean "
        << Secs(link["delay_sim_s"]["mean"].get<double>()) << ")\n";
  }
  if (link.contains("delay_warning")) out << "  warning: " << link["delay_warning"].get<std::string>() << "\n";
  if (link.contains("late_hops") && !link["late_hops"].value("honest", true)) {
    out << "  warning: " << LateHopsText(link["late_hops"].value("share", 0.0), link["late_hops"].value("bound_wall_s", 0.0))
        << " (the machine fell behind: fewer processes, or a lower factor)\n";
  }
  if (sum.contains("agents") && sum["agents"]["controller"].is_object() && !sum["agents"]["controller"].empty()) {
    const nlohmann::json& c = sum["agents"]["controller"];
    out << "  transactions (every robot): offers " << c.value("offers", 0) << ", halves committed "
        << c.value("committed", 0) << ", aborted " << c.value("aborted", 0) << ", no rule " << c.value("no_rule", 0)
        << ", busy " << c.value("busy_rejects", 0) << ", latches given up " << c.value("timeout_releases", 0)
        << ", lost in doubt " << c.value("lost_latches", 0) << "\n";
  }
}

// The recording and the files the run folder holds (a full disk leaves
// some out: each file is whole or absent).
void ReportFiles(const nlohmann::json& sum, std::ostream& out) {
  const std::string dir = sum.value("run_dir", "");
  if (sum.contains("recording")) {
    const nlohmann::json& r = sum["recording"];
    out << "  recording " << r.value("path", "") << " (" << r.value("message_count", uint64_t{0}) << " messages";
    if (r.contains("lost")) out << "; " << r["lost"].value("what", "");
    if (r.contains("error")) out << "; " << r.value("error", "");
    if (r.value("history_from_recording", false)) out << "; the history was rebuilt from it";
    out << ")\n";
  }
  const bool history = std::filesystem::exists(dir + "/history.pb"), summary = std::filesystem::exists(dir + "/summary.json");
  if (history && summary) {
    out << "  history " << dir << "/history.pb (flotilla check), summary " << dir << "/summary.json\n";
  } else if (history || summary) {
    out << "  " << (history ? "history " + dir + "/history.pb (flotilla check)" : "summary " + dir + "/summary.json")
        << "; not written: " << (history ? "summary.json" : "history.pb") << "\n";
  } else {
    out << "  not written: history.pb, summary.json\n";
  }
}

}  // namespace

void Report(const nlohmann::json& sum, std::ostream& out) {
  const int code = sum.value("exit_code", kExitSwarmFailed);
  const bool world = sum.contains("world") && sum["world"].is_object();
  // Why the world would not start (another run on the domain, a claimed
  // process): that alone, since nothing ran.
  if (world && sum["world"].contains("conflict")) {
    out << "flotilla run: the world refused to start (exit " << code << "): "
        << sum["world"]["conflict"].get<std::string>() << "\n"
        << "  run folder " << sum.value("run_dir", std::string()) << "\n";
    return;
  }
  out << "flotilla run: " << OutcomeName(code) << " (exit " << code << ")\n";
  if (world && sum["world"].contains("faults")) ReportWorld(sum["world"], sum.value("wall_s", 0.0), out);
  ReportBus(sum, out);
  if (!sum["ended_early"].empty()) out << "  ended early: " << sum["ended_early"].dump() << "\n";
  ReportFiles(sum, out);
}

}  // namespace flotilla::deploy
