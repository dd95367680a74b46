// Writes an MCAP file as it goes: messages gather in a chunk (schemas and
// channels inside the chunk that first uses them), each closed chunk is
// compressed (zstd, or not), written with its message indexes and its
// CRC, and indexed; Close writes the summary (schemas, channels, chunk
// indexes, statistics, summary offsets) and the footer, so that indexed
// readers seek. A file cut short (the process killed, the disk full) keeps
// every chunk written before it (mcap_reader.h recovers them). The first
// write error sticks: every later call returns it. Not thread-safe.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "monitor/mcap.h"
#include "synth/status.h"

namespace flotilla::monitor {

enum class McapCompression { kNone, kZstd };

struct McapWriterOptions {
  McapCompression compression = McapCompression::kZstd;
  int zstd_level = 1;                 // fast: a recorder must keep up
  size_t chunk_bytes = 1 << 20;       // a chunk closes at this uncompressed size
  std::string library = "flotilla";
  std::string profile;
};

struct McapWriterStats {
  uint64_t messages = 0, chunks = 0;
  uint64_t bytes_in = 0;    // message payloads
  uint64_t bytes_out = 0;   // the file so far
};

class McapWriter {
 public:
  // Creates (truncates) `path` and writes the magic and the header.
  static StatusOr<std::unique_ptr<McapWriter>> Create(const std::string& path, McapWriterOptions options = {});
  ~McapWriter();  // Close(), errors logged
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  uint16_t AddSchema(std::string name, std::string encoding, std::string data);
  uint16_t AddChannel(uint16_t schema_id, std::string topic, std::string message_encoding,
                      std::map<std::string, std::string> metadata = {});
  Status Write(uint16_t channel, uint32_t sequence, uint64_t log_time_ns, uint64_t publish_time_ns,
               std::string_view data);
  // Ends the current chunk and hands the file to the disk (fdatasync), so
  // that a crash keeps everything written so far.
  Status Flush();
  // The summary and the footer; the file is complete. Idempotent.
  Status Close();

  const McapWriterStats& stats() const { return stats_; }
  const Status& error() const { return error_; }
  const std::string& path() const { return path_; }

 private:
  McapWriter(std::string path, int fd, McapWriterOptions o);
  Status EndChunk();
  Status Emit(std::string_view bytes);  // to the file, CRC'd into the data section
  static void Record(std::string& out, uint8_t op, std::string_view content);
  void SchemaRecord(std::string& out, const mcap::Schema& s) const;
  void ChannelRecord(std::string& out, const mcap::Channel& c) const;
  static void ChunkIndexRecord(std::string& out, const mcap::ChunkIndex& ix);
  void StatisticsRecord(std::string& out);  // counts the schemas and channels first
  Status WriteDataEnd();
  Status WriteSummary();

  std::string path_;
  int fd_ = -1;
  McapWriterOptions o_;
  Status error_;
  bool closed_ = false;
  uint64_t offset_ = 0;     // bytes in the file
  uint32_t data_crc_ = 0;   // of the data section so far
  std::vector<mcap::Schema> schemas_;    // by id - 1
  std::vector<mcap::Channel> channels_;  // by id - 1
  std::set<uint16_t> schemas_out_, channels_out_;  // already in the file
  // The open chunk.
  std::string chunk_;
  std::map<uint16_t, std::string> chunk_index_;  // channel -> (time, offset) pairs, encoded
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;
  std::vector<mcap::ChunkIndex> chunk_indexes_;
  mcap::Statistics st_;
  McapWriterStats stats_;
};

}  // namespace flotilla::monitor
