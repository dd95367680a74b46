// `flotilla check HISTORY`: replays agent-level histories through the grammar.
#pragma once

#include <CLI/CLI.hpp>

#include <ostream>
#include <string>

namespace flotilla::deploy {

struct CheckArgs {
  std::string history_path;
  double max_disagreement_s = 10.0;
};

CLI::App* AddCheckCommand(CLI::App& app, CheckArgs& args);
int RunCheck(const CheckArgs& args, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
