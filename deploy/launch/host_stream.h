// The session between `flotilla run --hosts` and a host's supervisor
// (`flotilla host`), over an ssh session's standard input and output:
//
//   launcher -> host: "flotilla-host 1 LENGTH\n" and LENGTH bytes of a
//                     binary HostLaunch (idl/flotilla.proto); then nothing,
//                     until the launcher closes it: the host's processes stop.
//   host -> launcher: lines, each a word and its fields:
//                     "started NAME PID", "ended NAME EXIT SIGNAL",
//                     "file NAME LENGTH" followed by LENGTH bytes, "done".
//                     A file larger than one frame comes as "part NAME
//                     LENGTH" frames, its pieces in order, and its last
//                     piece as the "file" frame: nothing else comes between.
//
// Both ends are input to the other: lengths are bounded, names are plain
// file names, and anything else is an error that names the host.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "flotilla.pb.h"
#include "synth/status.h"

namespace flotilla::deploy {

inline constexpr size_t kMaxLaunchBytes = 64u << 20;   // a plan, its ruleset and credentials
inline constexpr size_t kMaxHostFrameBytes = 256u << 20;  // one frame of a file sent back
inline constexpr size_t kHostFilePartBytes = 16u << 20;   // what a host puts in a frame of a larger file
inline constexpr uint64_t kMaxHostFileBytes = uint64_t{64} << 30;  // a file sent back, in frames (a recording)
inline constexpr uint64_t kMaxHostLogBytes = 256u << 20;  // a runaway log: its start is sent back

// The launcher's first and only words.
std::string LaunchFrame(const pb::HostLaunch& launch);
// Reads that frame from `fd` (blocking); errors say what was wrong.
StatusOr<pb::HostLaunch> ReadLaunch(int fd);

// What a host says.
std::string StartedLine(const std::string& name, int pid);
std::string EndedLine(const std::string& name, int exit_code, int signal);
std::string FrameHeader(const char* word, const std::string& name, size_t length);  // "file NAME LENGTH\n"
std::string FileFrame(const std::string& name, std::string_view content);
std::string PartFrame(const std::string& name, std::string_view content);
inline constexpr char kDoneLine[] = "done\n";

// The world's process, on the host that runs it (HostLaunch.world), and
// the files it leaves: what that host sends back beside its agents'.
inline constexpr char kWorldName[] = "world";
inline constexpr std::array<const char*, 3> kWorldFiles = {"world.log", "world.json", "history.pb"};
inline bool IsWorldFile(const std::string& name) {
  return std::find(kWorldFiles.begin(), kWorldFiles.end(), name) != kWorldFiles.end();
}
// The same for the monitor (HostLaunch.monitor). Its dashboard's URL is
// said as the file monitor.url, sent as soon as the monitor wrote it.
inline constexpr char kMonitorName[] = "monitor";
inline constexpr char kDashboardUrlFile[] = "monitor.url";
inline constexpr std::array<const char*, 2> kMonitorFiles = {"monitor.log", "recording.mcap"};
inline bool IsMonitorFile(const std::string& name) {
  return std::find(kMonitorFiles.begin(), kMonitorFiles.end(), name) != kMonitorFiles.end();
}

// A file name a host may send back or be sent: letters, digits, ._- in
// '/'-separated parts, none empty, "." or "..", none leading '-'.
bool SafeRelativePath(const std::string& path);

// Sends the file at `path` as `name`, in frames of up to `part_bytes`,
// through `say` (each frame's header, then its bytes; false: the launcher
// is gone, stop); at most `max_bytes` of it (a log's start). Read as it is
// sent: never loaded whole.
Status SendFileFrames(const std::string& path, const std::string& name, uint64_t max_bytes, size_t part_bytes,
                      const std::function<bool(std::string_view)>& say);

// A file up to this size comes out of the reader whole, as one kFile event
// (a URL, a report); a larger one as kPart events of its bytes as they
// arrive, then a kFile event with the last of them.
inline constexpr size_t kWholeFileBytes = 1u << 20;

struct HostEvent {
  enum class Kind { kStarted, kEnded, kFile, kPart, kDone };
  Kind kind = Kind::kStarted;
  std::string name;
  int pid = 0;
  int exit_code = -1;
  int signal = 0;
  std::string content;  // kFile, kPart: the file's bytes (after kParts, a kFile holds the last of them)
};

// Parses what a host says, as it arrives in pieces.
class HostStreamReader {
 public:
  explicit HostStreamReader(std::string host, uint64_t max_file_bytes = kMaxHostFileBytes)
      : host_(std::move(host)), max_file_bytes_(max_file_bytes) {}
  // The events the bytes complete; an error (and nothing more) once the
  // stream breaks its format.
  StatusOr<std::vector<HostEvent>> Feed(const char* data, size_t n);
  bool mid_file() const { return file_left_ > 0; }

 private:
  Status Line(const std::string& line, std::vector<HostEvent>& out);

  std::string host_;
  uint64_t max_file_bytes_;
  std::string pending_;  // an unfinished line
  HostEvent file_;       // the frame being received
  size_t file_left_ = 0;
  bool streaming_ = false;  // its bytes go out as they arrive
  std::string parts_of_;  // the file whose parts came, until its last piece
  uint64_t parts_bytes_ = 0;
  bool broken_ = false;
};

}  // namespace flotilla::deploy
