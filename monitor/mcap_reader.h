// Reads an MCAP file (mcap.h): through its summary when it has one
// (schemas, channels, chunk indexes, statistics, with the footer's CRC
// checked), or, when it was cut short or has no summary, by a scan from the
// start that keeps every complete chunk whose CRC holds and says what was
// lost. Messages come chunk by chunk (ForEach), or for a span of log time
// in log-time order (Read), decompressing only the chunks that overlap it.
// Bad input is an error or a loss report, never a crash.
#pragma once

#include <cstdint>
#include <functional>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "monitor/mcap.h"
#include "synth/status.h"

namespace flotilla::monitor {

// How the file was found.
struct McapIntegrity {
  bool indexed = false;        // read through a summary (the file was closed)
  bool complete = false;       // magic, header, data end, summary, footer, magic
  uint64_t file_bytes = 0;
  uint64_t bytes_lost = 0;     // after the last whole record or chunk kept
  uint64_t chunks_dropped = 0; // chunks whose CRC failed or that did not decompress
  std::string what;            // one sentence for the user when not complete
};

class McapReader {
 public:
  static StatusOr<std::unique_ptr<McapReader>> Open(const std::string& path);
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  const McapIntegrity& integrity() const { return integrity_; }
  const std::map<uint16_t, mcap::Schema>& schemas() const { return schemas_; }
  const std::map<uint16_t, mcap::Channel>& channels() const { return channels_; }
  const std::vector<mcap::ChunkIndex>& chunks() const { return chunks_; }  // in file order
  // From the summary, or counted while scanning.
  const mcap::Statistics& statistics() const { return stats_; }
  std::optional<uint16_t> ChannelByTopic(const std::string& topic) const;

  // Every message, chunk by chunk in file order (within a chunk, as
  // written); `f` returns false to stop.
  using Visit = std::function<bool(const mcap::Message&)>;
  Status ForEach(const Visit& f) const;
  // Messages with log time in [start, end), in log-time order (ties in
  // file order), from the chunks that overlap the span only; `channels`
  // (if given) filters.
  Status Read(uint64_t start, uint64_t end, const Visit& f, const std::set<uint16_t>* channels = nullptr) const;

 private:
  McapReader(std::string path, int fd, uint64_t size);
  Status ReadSummary();  // false-ish (not ok) when there is none to trust
  void Scan();           // the recovery path
  void ScanChunk(uint64_t at, uint64_t len, const std::string& record);
  void CountMessage(std::string_view content);  // a message record, into the statistics
  StatusOr<std::string> ChunkRecords(const mcap::ChunkIndex& ix) const;
  void ParseRecords(std::string_view records, bool in_chunk, const Visit* f, bool* stop) const;
  bool Pread(uint64_t at, uint64_t n, std::string& out) const;
  void Learn(uint8_t op, std::string_view content);

  std::string path_;
  int fd_ = -1;
  uint64_t size_ = 0;
  // The chunks decompressed last (a replay reads the same ones again and
  // again as it plays): offset -> records, oldest first.
  mutable std::deque<std::pair<uint64_t, std::shared_ptr<const std::string>>> cache_;
  std::shared_ptr<const std::string> Cached(const mcap::ChunkIndex& ix, Status* st) const;
  McapIntegrity integrity_;
  std::map<uint16_t, mcap::Schema> schemas_;
  std::map<uint16_t, mcap::Channel> channels_;
  std::vector<mcap::ChunkIndex> chunks_;
  mcap::Statistics stats_;
};

}  // namespace flotilla::monitor
