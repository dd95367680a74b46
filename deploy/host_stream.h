// The session between `flotilla run --hosts` and a host's supervisor
// (`flotilla host`), over an ssh session's standard input and output:
//
//   launcher -> host: "flotilla-host 1 LENGTH\n" and LENGTH bytes of a
//                     binary HostLaunch (idl/flotilla.proto); then nothing,
//                     until the launcher closes it: the host's processes stop.
//   host -> launcher: lines, each a word and its fields:
//                     "started NAME PID", "ended NAME EXIT SIGNAL",
//                     "file NAME LENGTH" followed by LENGTH bytes, "done".
//
// Both ends are input to the other: lengths are bounded, names are plain
// file names, and anything else is an error that names the host.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "flotilla.pb.h"
#include "synth/status.h"

namespace flotilla::deploy {

inline constexpr size_t kMaxLaunchBytes = 64u << 20;   // a plan, its ruleset and credentials
inline constexpr size_t kMaxHostFileBytes = 256u << 20;  // one log or report sent back

// The launcher's first and only words.
std::string LaunchFrame(const pb::HostLaunch& launch);
// Reads that frame from `fd` (blocking); errors say what was wrong.
StatusOr<pb::HostLaunch> ReadLaunch(int fd);

// What a host says.
std::string StartedLine(const std::string& name, int pid);
std::string EndedLine(const std::string& name, int exit_code, int signal);
std::string FileFrame(const std::string& name, const std::string& content);
inline constexpr char kDoneLine[] = "done\n";

// The world's process, on the host that runs it (HostLaunch.world), and
// the files it leaves: what that host sends back beside its agents'.
inline constexpr char kWorldName[] = "world";
inline bool IsWorldFile(const std::string& name) {
  return name == "world.log" || name == "world.json" || name == "history.pb";
}
// The same for the monitor (HostLaunch.monitor). Its dashboard's URL is
// said as the file monitor.url, sent as soon as the monitor wrote it.
inline constexpr char kMonitorName[] = "monitor";
inline constexpr char kDashboardUrlFile[] = "monitor.url";
inline bool IsMonitorFile(const std::string& name) { return name == "monitor.log" || name == "recording.mcap"; }

// A file name a host may send back or be sent: letters, digits, ._- in
// '/'-separated parts, none empty, "." or "..", none leading '-'.
bool SafeRelativePath(const std::string& path);

struct HostEvent {
  enum class Kind { kStarted, kEnded, kFile, kDone };
  Kind kind = Kind::kStarted;
  std::string name;
  int pid = 0;
  int exit_code = -1;
  int signal = 0;
  std::string content;  // kFile
};

// Parses what a host says, as it arrives in pieces.
class HostStreamReader {
 public:
  explicit HostStreamReader(std::string host) : host_(std::move(host)) {}
  // The events the bytes complete; an error (and nothing more) once the
  // stream breaks its format.
  StatusOr<std::vector<HostEvent>> Feed(const char* data, size_t n);
  bool mid_file() const { return file_left_ > 0; }

 private:
  Status Line(const std::string& line, std::vector<HostEvent>& out);

  std::string host_;
  std::string pending_;  // an unfinished line
  HostEvent file_;       // the file being received
  size_t file_left_ = 0;
  bool broken_ = false;
};

}  // namespace flotilla::deploy
