#include "deploy/report/recording_history_io.h"

#include <cstring>
#include <fstream>

#include "deploy/io/run_plan.h"
#include "deploy/io/schedule_io.h"
#include "monitor/mcap.h"
#include "monitor/recording_history.h"

namespace flotilla::deploy {

bool IsRecording(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in.gcount() == 8 && std::memcmp(magic, monitor::mcap::kMagic, 8) == 0;
}

monitor::LiveReader LiveInterventionReader(const LoadedPlan& plan) {
  const int modules = static_cast<int>(plan.proto.modules());
  return [modules](const pb::Intervention& x) {
    return InterventionFromProto(x, "a recorded live intervention", modules, {}, ScheduleForm::kResolved);
  };
}

StatusOr<LoadedHistory> LoadRecordingHistory(const monitor::McapReader& r, const std::string& path) {
  auto plan = monitor::PlanOfRecording(r);
  if (!plan.ok()) return plan.status().WithPrefix(path);
  auto loaded = CheckRunPlan(*plan, SourceMap(path + " (its run plan)", nullptr, nullptr));
  if (!loaded.ok()) return loaded.status();
  auto h = monitor::HistoryFromRecording(r, loaded->ruleset.ruleset, loaded->ruleset.target,
                                         static_cast<int>(loaded->proto.modules()), loaded->interventions,
                                         LiveInterventionReader(*loaded));
  if (!h.ok()) return h.status().WithPrefix(path);
  LoadedHistory out;
  out.ruleset = loaded->ruleset;
  out.runs.push_back(HistoryRun{0, std::move(h).value()});
  return out;
}

}  // namespace flotilla::deploy
