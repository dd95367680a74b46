// History files: what agent-level runs did, rule by rule (binary Protobuf,
// idl/flotilla.proto HistoryFile), for `flotilla check`.
#pragma once

#include <string>
#include <vector>

#include "deploy/io/ruleset_io.h"
#include "flotilla.pb.h"
#include "world/history.h"

namespace flotilla::deploy {

inline constexpr uint32_t kMaxHistoryModules = 1'000'000;  // as a run plan's swarm at most

struct HistoryRun {
  uint32_t run = 0;
  world::History history;
};

struct LoadedHistory {
  RulesetFile ruleset;
  std::vector<HistoryRun> runs;
};

// Writes atomically. `ruleset` is the proto of the ruleset the runs used.
Status WriteHistoryFile(const std::string& path, const pb::Ruleset& ruleset, const std::vector<HistoryRun>& runs);

StatusOr<LoadedHistory> LoadHistoryFile(const std::string& path);
// `bytes` as read from `path` (named in errors).
StatusOr<LoadedHistory> ParseHistoryFile(const std::string& path, const std::string& bytes);

}  // namespace flotilla::deploy
