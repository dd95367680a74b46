#include "deploy/cli/run_command.h"

#include <CLI/CLI.hpp>


#include "deploy/cli/cli_checks.h"
#include "deploy/cli/setup_flags.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/run_once.h"
#include "deploy/report/delay_honesty.h"
#include "deploy/study/run_study.h"
#include "deploy/study/slurm_array.h"
#include "deploy/study/sweep.h"

namespace flotilla::deploy {

namespace {

// A study's flags: its runs, sweep and jobs, and where it runs.
void AddStudyFlags(CLI::App& cmd, RunArgs& a) {
  cmd.add_option("--runs", a.overrides.runs,
                  "A study: this many runs, each its own processes and run folder under --out "
                  "(seeds seed, seed+1, ...); study.csv and study.json sum them up");
  cmd.add_option("--jobs", a.jobs,
                  "A study: runs side by side, each its own DDS domain and run folder (default: one a core, as the "
                  "host's limits allow; 1 with --dashboard, --hosts or a fixed --domain)")
      ->check(AtLeast(1));
  cmd.add_option("--sweep", a.sweep,
                  "A study at each value: KEY=V1,V2,... with KEY one of " + SweepKeys() +
                      " (as flotilla sim --sweep; --runs at each)");
  cmd.add_flag("--compare-agents", a.compare_agents,
               "A study: run the in-process agent level on each value too, seeded as the process runs, its figures "
               "beside theirs (study.csv rows of level \"agents\")");
  cmd.add_flag("--resume", a.resume,
                "A study: keep the runs an earlier study left in --out that ended under the plan this one gives "
                "them (an interrupted study, or more runs or values), and run only the rest");
  cmd.add_flag("--slurm", a.slurm,
                "A study as a Slurm job array, one run a task: written to <out>/slurm/study.sbatch, submitted with "
                "sbatch, waited for, and gathered as a study run here would be (--jobs caps the tasks at once; "
                "Ctrl-C leaves the array running, and --resume gathers it later). The study folder and flotilla "
                "must be on a file system every node shares");
  cmd.add_option("--sbatch", a.sbatch_options,
                  "With --slurm: an sbatch option for the array, one a flag (--sbatch=--partition=short "
                  "--sbatch=--time=30), written into the script after flotilla's own");
  cmd.add_option("--slurm-task", a.slurm_task, "Task N of a study's Slurm job array (its script passes it)")
      ->check(AtLeast(0))
      ->group("");
}

}  // namespace

CLI::App* AddRunCommand(CLI::App& app, RunArgs& a) {
  CLI::App* cmd = app.add_subcommand("run", "Run a scenario as a swarm of processes over Cyclone DDS");
  SimOverrides& o = a.overrides;
  cmd->add_option("scenario", a.scenario_path, "Scenario file (.textproto); flags override its fields")->required();
  cmd->add_option("--out", a.out_dir, "Run folder (default runs/<scenario>-<date>-<time>)");
  AddSwarmFlags(*cmd, o);
  AddLinkFlags(*cmd, o, "");
  cmd->add_option("--rtf", o.real_time_factor,
                  "Real-time factor: simulated seconds per wall second. The bus's own latency (about 2 ms p99) is "
                  "multiplied by it: keep factor x 2 ms below a tenth of the smallest --link-delay (warned otherwise), "
                  "or use --virtual-time, where delays are exact");
  cmd->add_option("--robots-per-process", o.robots_per_process, "Robots hosted by each agent process (scaling mode if > 1)");
  cmd->add_option("--domain", o.domain_id, "DDS domain id (default: a free one in 60..101 is leased)");
  cmd->add_option("--discovery", o.discovery, "all (every process finds every other), hub (only the world; O(N)) or auto (hub above 32 processes)");
  cmd->add_option("--target-yield", o.target_yield, "Stop at this yield (default: the most the living robots allow)");
  cmd->add_option("--time-limit", o.time_limit_s, "Stop after this many simulated seconds");
  cmd->add_option("--pose-rate", o.pose_rate_hz,
                  "Spatial worlds: poses written per wall second (default " + HelpNumber(SwarmOptions{}.pose_rate_hz) + ")");
  cmd->add_option("--late-hop-ms", o.late_hop_ms,
                  "Real time: a link message later (wall) than its delay by more than this is late; more than 1 % "
                  "late and the run says its delays are not honest (default " +
                      HelpNumber(SwarmOptions{}.late_hop_s * 1e3) + ")");
  cmd->add_option("--discovery-timeout", o.discovery_timeout_s,
                  "Wall seconds the world waits for every robot before the clock starts (default " +
                      HelpNumber(SwarmOptions{}.discovery_timeout_s) + ")");
  cmd->add_flag_callback("--virtual-time", [&o] { o.virtual_time = true; },
                         "Virtual time (swarm.time \"virtual\"): the world grants time to the processes round by "
                         "round; link delays are exact, --rtf does not apply, and a run is a function of its seed");
  cmd->add_option("--restart", o.restart,
                  "A robot process that dies mid-run: never (default: its robots stay given up) or fresh (started "
                  "again by its host, its robots back with their initial labels; real time only)")
      ->check(CLI::IsMember({"never", "fresh"}));
  cmd->add_flag_callback("--secure", [&o] { o.secure = true; },
                         "DDS Security: a certificate authority for the run, an identity and permissions per process; "
                         "only the run's processes join its domain, payloads encrypted (swarm.security)");
  cmd->add_option("--wall-limit", a.wall_limit_s, "Stop after this many wall seconds (exit 1: the run's condition not met)")
      ->check(AtLeast(0));
  AddStudyFlags(*cmd, a);
  cmd->add_flag("--dashboard{" + std::to_string(kDefaultDashboardPort) + "}", a.dashboard_flag,
                "Start the live dashboard with the run and print its URL (--dashboard=PORT; default " +
                    std::to_string(kDefaultDashboardPort) + ", or any free port if that one is taken; 0: any free port)")
      ->check(Within(0, 65535));
  cmd->add_flag("--require-token", a.require_token, "The dashboard asks for its printed token even on loopback");
  cmd->add_flag("!--no-record", a.record, "Do not record the run (recording.mcap in the run folder)");
  cmd->add_flag("--record-links", a.record_links, "Record every link message too (many)");
  cmd->add_option("--hosts", a.hosts_path,
                  "Run over several hosts (a hosts file, deploy/hosts/*.textproto): the world and the monitor on their hosts (world_host, monitor_host), "
                  "the agents placed on the hosts and started over ssh, every file collected into the run folder; or slurm: "
                  "the nodes of the Slurm allocation this runs in, the others started by srun");
  cmd->add_option("--dds-config", a.dds_config, "Cyclone DDS configuration (default: cyclonedds.xml beside flotilla)");
  cmd->add_option("--process-log-level", a.log_level, "Log level of the world and agent processes")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  cmd->add_option("--format", a.format, "What to print at the end")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  cmd->callback([cmd, &a] {
    a.dashboard = cmd->count("--dashboard") > 0;
    if (a.require_token && !a.dashboard) throw CLI::ValidationError("--require-token", "is for --dashboard");
    if (!a.sbatch_options.empty() && !a.slurm) throw CLI::ValidationError("--sbatch", "is for --slurm");
    for (const std::string& option : a.sbatch_options) {
      if (Status st = CheckSbatchOption(option); !st.ok()) throw CLI::ValidationError(st.message());
    }
    if (a.dashboard) a.dashboard_port = std::stoi(a.dashboard_flag);  // a whole number in range (Within)
  });
  return cmd;
}

int RunRun(const RunArgs& a, std::ostream& out, std::ostream& err) {
  auto setup = LoadRunSetup(a);
  if (!setup.ok()) {
    err << "flotilla run: " << setup.status().message() << "\n";
    return ExitCodeFor(setup.status());
  }
  // Said once, before anything starts (a study's runs all share them): the
  // scenario's warnings, and the factor against the delays studied from
  // the bus's typical latency (the end of a run says what it measured).
  for (const std::string& w : setup->warnings) err << "flotilla run: warning: " << w << "\n";
  if (auto w = DelayWarning(setup->swarm.real_time_factor, SmallestDelay(setup->agent.link.delay),
                            setup->swarm.real_time_factor * kTypicalBusHopP99WallS, false);
      w && !setup->swarm.virtual_time) {
    err << "flotilla run: warning: " << *w << "\n";
  }
  if (IsStudy(a, *setup)) return RunStudy(a, *setup, out, err);
  if (a.slurm) {
    err << "flotilla run: --slurm runs a study (--runs N, --sweep KEY=...); a single run needs no job array\n";
    return kExitBadInput;
  }
  return RunOnce(a, *setup, out, err).code;
}

}  // namespace flotilla::deploy
