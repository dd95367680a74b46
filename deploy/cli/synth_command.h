// `flotilla synth`: synthesize a ruleset for a target (or load one), print it
// with its analysis, and optionally check invariants and verify it.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace flotilla::deploy {

struct SynthArgs {
  std::string target_path;
  std::string ruleset_path;  // --ruleset: analyse/verify a ruleset file instead
  std::string algorithm = "rgs";
  int smax = 2;
  int root = 0;
  std::vector<int> flip;
  std::string out_path;
  std::string format = "paper";
  bool check = false;
  bool verify = false;
  bool verify_async = false;  // --async: updates as messages in flight
  std::string protocol = "plain";  // --protocol locked: links and unlinks only between quiescent components
  std::optional<int> modules;
  size_t max_states = 1'000'000;
};

// Registers the subcommand; its options fill `args`.
CLI::App* AddSynthCommand(CLI::App& app, SynthArgs& args);

// Runs it; returns the process exit code (deploy/io/exit_code.h).
int RunSynth(const SynthArgs& args, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
