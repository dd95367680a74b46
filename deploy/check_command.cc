#include "deploy/check_command.h"

#include "deploy/exit_code.h"
#include "deploy/history_io.h"

namespace flotilla::deploy {

CLI::App* AddCheckCommand(CLI::App& app, CheckArgs& a) {
  CLI::App* cmd = app.add_subcommand(
      "check", "Replay a history (from flotilla sim --level agents --history) and report every invalid step");
  cmd->add_option("history", a.history_path, "History file")->required();
  cmd->add_option("--max-disagreement", a.max_disagreement_s,
                  "Longest time (s) the two ends of a bond may disagree")
      ->capture_default_str();
  return cmd;
}

int RunCheck(const CheckArgs& a, std::ostream& out, std::ostream& err) {
  auto h = LoadHistoryFile(a.history_path);
  if (!h.ok()) {
    err << "flotilla check: " << h.status().message() << "\n";
    return ExitCodeFor(h.status());
  }
  size_t problems = 0, applications = 0;
  for (const HistoryRun& r : h->runs) {
    const world::CheckReport rep = world::CheckHistory(r.history, h->ruleset.ruleset, a.max_disagreement_s);
    applications += rep.applications;
    problems += rep.problems.size();
    for (const std::string& p : rep.problems) out << "run " << r.run << ": " << p << "\n";
  }
  out << "checked " << h->runs.size() << " run(s), " << applications << " rule applications: "
      << (problems == 0 ? std::string("every one a valid step") : std::to_string(problems) + " problem(s)") << "\n";
  return problems == 0 ? kExitDone : kExitRunFailed;
}

}  // namespace flotilla::deploy
