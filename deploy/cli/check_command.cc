#include "deploy/cli/check_command.h"

#include "deploy/io/exit_code.h"
#include "deploy/io/history_io.h"
#include "deploy/report/recording_history_io.h"
#include "monitor/mcap_reader.h"

namespace flotilla::deploy {

CLI::App* AddCheckCommand(CLI::App& app, CheckArgs& a) {
  CLI::App* cmd = app.add_subcommand(
      "check", "Replay a history (history.pb, or a run's recording.mcap) and report every invalid step");
  cmd->add_option("history", a.history_path, "History file, or a recording (MCAP)")->required();
  cmd->add_option("--max-disagreement", a.max_disagreement_s,
                  "Longest time (s) the two ends of a bond may disagree")
      ->capture_default_str();
  return cmd;
}

namespace {

// A recording's rule events as the history the world would have written.
StatusOr<LoadedHistory> ReadRecordingHistory(const std::string& path, std::ostream& out) {
  auto r = monitor::McapReader::Open(path);
  if (!r.ok()) return r.status();
  if (!(*r)->integrity().complete) out << path << ": " << (*r)->integrity().what << "; checking what it holds\n";
  return LoadRecordingHistory(**r, path);
}

}  // namespace

int RunCheck(const CheckArgs& a, std::ostream& out, std::ostream& err) {
  auto h = IsRecording(a.history_path) ? ReadRecordingHistory(a.history_path, out) : LoadHistoryFile(a.history_path);
  if (!h.ok()) {
    err << "flotilla check: " << h.status().message() << "\n";
    return ExitCodeFor(h.status());
  }
  size_t problems = 0, applications = 0, undone = 0;
  for (const HistoryRun& r : h->runs) {
    const world::CheckReport rep = world::CheckHistory(r.history, h->ruleset.ruleset, a.max_disagreement_s);
    applications += rep.applications;
    problems += rep.problems.size();
    undone += rep.undone_by_reset;
    for (const std::string& p : rep.problems) out << "run " << r.run << ": " << p << "\n";
  }
  out << "checked " << h->runs.size() << " run(s), " << applications << " rule applications: "
      << (problems == 0 ? std::string("every one a valid step") : std::to_string(problems) + " problem(s)") << "\n";
  if (undone > 0) {
    out << "  " << undone << " half(s) in doubt, whose peer never applied its own, undone by their robot's reset in time\n";
  }
  return problems == 0 ? kExitDone : kExitRunFailed;
}

}  // namespace flotilla::deploy
