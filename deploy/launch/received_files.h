// The files a remote host sends back at the end of a run
// (deploy/launch/host_stream.h), written into the launcher's run folder as they
// arrive: each whole or not at all (a recording of gigabytes is never held
// in memory), only the names the host's own processes leave, and never
// over a file that is already there.
#pragma once

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "deploy/io/atomic_file.h"
#include "deploy/launch/host_stream.h"
#include "synth/status.h"

namespace flotilla::deploy {

class ReceivedFiles {
 public:
  ReceivedFiles(std::string host, std::filesystem::path run_dir, std::set<std::string> expected)
      : host_(std::move(host)), run_dir_(std::move(run_dir)), expected_(std::move(expected)) {}

  // A kPart or kFile event of the host's stream, in its order.
  void Take(const HostEvent& e);

  // The files written whole, in the order they were completed.
  const std::vector<std::string>& written() const { return written_; }
  // The first file that could not be written (a full disk), or Ok.
  const Status& error() const { return error_; }
  // A file whose pieces had begun when the stream ended: it is not there.
  bool mid_file() const { return open_.has_value() || !dropping_.empty(); }

 private:
  void Begin(const std::string& name);

  std::string host_;
  std::filesystem::path run_dir_;
  std::set<std::string> expected_;
  std::optional<AtomicFileWriter> open_;  // the file being received
  std::string dropping_;                  // a file refused: its pieces are skipped
  std::vector<std::string> written_;
  Status error_ = Status::Ok();
};

}  // namespace flotilla::deploy
