#include "deploy/launch/received_files.h"

#include <spdlog/spdlog.h>

namespace flotilla::deploy {

namespace fs = std::filesystem;

void ReceivedFiles::Begin(const std::string& name) {
  std::error_code ec;
  if (!expected_.count(name)) {
    spdlog::warn("host {} sent {}, not a file of its own processes: dropped", host_, name);
    dropping_ = name;
    return;
  }
  if (fs::exists(run_dir_ / name, ec)) {
    spdlog::warn("host {} sent {}, which the run folder has already: the host's is dropped", host_, name);
    dropping_ = name;
    return;
  }
  auto w = AtomicFileWriter::Open((run_dir_ / name).string());
  if (!w.ok()) {
    if (error_.ok()) error_ = Status::DataLoss(w.status().message());
    spdlog::error("host {}'s {} is not written: {}", host_, name, w.status().message());
    dropping_ = name;
    return;
  }
  open_.emplace(std::move(w).value());
}

void ReceivedFiles::Take(const HostEvent& e) {
  if (e.kind != HostEvent::Kind::kPart && e.kind != HostEvent::Kind::kFile) return;
  const bool last = e.kind == HostEvent::Kind::kFile;
  if (!open_ && dropping_.empty()) Begin(e.name);
  if (!dropping_.empty()) {
    if (last) dropping_.clear();
    return;
  }
  Status st = open_->Append(e.content);
  if (st.ok() && last) st = open_->Commit();
  if (!st.ok()) {
    if (error_.ok()) error_ = Status::DataLoss(st.message());
    spdlog::error("host {}'s {} is not written: {}", host_, e.name, st.message());
    open_.reset();  // its temporary file goes with it
    if (!last) dropping_ = e.name;
    return;
  }
  if (last) {
    written_.push_back(e.name);
    open_.reset();
  }
}

}  // namespace flotilla::deploy
