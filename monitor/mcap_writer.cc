#include "monitor/mcap_writer.h"

#include <errno.h>
#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>

#include "monitor/crc32.h"

namespace flotilla::monitor {

using mcap::Out;

StatusOr<std::unique_ptr<McapWriter>> McapWriter::Create(const std::string& path, McapWriterOptions o) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Status::Unavailable("cannot write " + path + ": " + std::strerror(errno));
  std::unique_ptr<McapWriter> w(new McapWriter(path, fd, std::move(o)));
  std::string head(mcap::kMagic, 8), content;
  Out c(content);
  c.Str(w->o_.profile);
  c.Str(w->o_.library);
  Record(head, mcap::kHeader, content);
  if (Status st = w->Emit(head); !st.ok()) return st;
  return w;
}

McapWriter::McapWriter(std::string path, int fd, McapWriterOptions o) : path_(std::move(path)), fd_(fd), o_(std::move(o)) {}

McapWriter::~McapWriter() {
  if (Status st = Close(); !st.ok()) spdlog::warn("{}", st.message());
}

void McapWriter::Record(std::string& out, uint8_t op, std::string_view content) {
  Out o(out);
  o.U8(op);
  o.U64(content.size());
  o.Bytes(content);
}

void McapWriter::SchemaRecord(std::string& out, const mcap::Schema& s) const {
  std::string c;
  Out o(c);
  o.U16(s.id);
  o.Str(s.name);
  o.Str(s.encoding);
  o.Str(s.data);
  Record(out, mcap::kSchema, c);
}

void McapWriter::ChannelRecord(std::string& out, const mcap::Channel& ch) const {
  std::string c;
  Out o(c);
  o.U16(ch.id);
  o.U16(ch.schema_id);
  o.Str(ch.topic);
  o.Str(ch.message_encoding);
  o.StrMap(ch.metadata);
  Record(out, mcap::kChannel, c);
}

uint16_t McapWriter::AddSchema(std::string name, std::string encoding, std::string data) {
  const auto id = static_cast<uint16_t>(schemas_.size() + 1);
  schemas_.push_back({id, std::move(name), std::move(encoding), std::move(data)});
  return id;
}

uint16_t McapWriter::AddChannel(uint16_t schema_id, std::string topic, std::string message_encoding,
                                std::map<std::string, std::string> metadata) {
  const auto id = static_cast<uint16_t>(channels_.size() + 1);
  channels_.push_back({id, schema_id, std::move(topic), std::move(message_encoding), std::move(metadata)});
  return id;
}

Status McapWriter::Emit(std::string_view bytes) {
  if (!error_.ok()) return error_;
  size_t at = 0;
  while (at < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + at, bytes.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error_ = Status::DataLoss(path_ + ": " + (n < 0 ? std::strerror(errno) : "nothing written") +
                                " (the recording keeps what was written before)");
      return error_;
    }
    at += static_cast<size_t>(n);
  }
  data_crc_ = Crc32(data_crc_, bytes);
  offset_ += bytes.size();
  stats_.bytes_out = offset_;
  return Status::Ok();
}

Status McapWriter::Write(uint16_t channel, uint32_t sequence, uint64_t log_time, uint64_t publish_time,
                         std::string_view data) {
  if (!error_.ok()) return error_;
  if (closed_) return Status::FailedPrecondition(path_ + ": written after it was closed");
  if (channel == 0 || channel > channels_.size()) {
    return Status::InvalidArgument(path_ + ": no channel " + std::to_string(channel));
  }
  // A channel's (and its schema's) record goes into the chunk that first
  // uses it: a reader of any prefix of the file meets it before its messages.
  const mcap::Channel& ch = channels_[channel - 1];
  if (!channels_out_.count(channel)) {
    if (ch.schema_id != 0 && !schemas_out_.count(ch.schema_id) && ch.schema_id <= schemas_.size()) {
      SchemaRecord(chunk_, schemas_[ch.schema_id - 1]);
      schemas_out_.insert(ch.schema_id);
    }
    ChannelRecord(chunk_, ch);
    channels_out_.insert(channel);
  }
  const uint64_t at = chunk_.size();
  std::string content;
  content.reserve(22 + data.size());
  Out o(content);
  o.U16(channel);
  o.U32(sequence);
  o.U64(log_time);
  o.U64(publish_time);
  o.Bytes(data);
  Record(chunk_, mcap::kMessage, content);
  Out idx(chunk_index_[channel]);
  idx.U64(log_time);
  idx.U64(at);
  if (!chunk_has_messages_) {
    chunk_start_ = chunk_end_ = log_time;
    chunk_has_messages_ = true;
  }
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  // The file's statistics.
  if (st_.message_count == 0) st_.message_start_time = st_.message_end_time = log_time;
  st_.message_start_time = std::min(st_.message_start_time, log_time);
  st_.message_end_time = std::max(st_.message_end_time, log_time);
  ++st_.message_count;
  ++st_.channel_message_counts[channel];
  ++stats_.messages;
  stats_.bytes_in += data.size();
  if (chunk_.size() >= o_.chunk_bytes) return EndChunk();
  return Status::Ok();
}

Status McapWriter::EndChunk() {
  if (chunk_.empty()) return Status::Ok();
  std::string body;  // the records, compressed or not
  std::string compression;
  if (o_.compression == McapCompression::kZstd) {
    body.resize(ZSTD_compressBound(chunk_.size()));
    const size_t n = ZSTD_compress(body.data(), body.size(), chunk_.data(), chunk_.size(), o_.zstd_level);
    if (ZSTD_isError(n)) return error_ = Status::Internal(std::string("zstd: ") + ZSTD_getErrorName(n));
    body.resize(n);
    compression = "zstd";
  } else {
    body = chunk_;
  }
  std::string content;
  Out o(content);
  o.U64(chunk_has_messages_ ? chunk_start_ : 0);
  o.U64(chunk_has_messages_ ? chunk_end_ : 0);
  o.U64(chunk_.size());
  o.U32(Crc32(0, chunk_));
  o.Str(compression);
  o.U64(body.size());
  o.Bytes(body);
  std::string out;
  Record(out, mcap::kChunk, content);
  mcap::ChunkIndex ix;
  ix.message_start_time = chunk_has_messages_ ? chunk_start_ : 0;
  ix.message_end_time = chunk_has_messages_ ? chunk_end_ : 0;
  ix.chunk_start_offset = offset_;
  ix.chunk_length = out.size();
  ix.compression = compression;
  ix.compressed_size = body.size();
  ix.uncompressed_size = chunk_.size();
  const uint64_t index_start = offset_ + out.size();
  for (const auto& [channel, entries] : chunk_index_) {
    ix.message_index_offsets[channel] = offset_ + out.size();
    std::string c;
    Out m(c);
    m.U16(channel);
    m.Str(entries);
    Record(out, mcap::kMessageIndex, c);
  }
  ix.message_index_length = offset_ + out.size() - index_start;
  if (Status st = Emit(out); !st.ok()) return st;
  chunk_indexes_.push_back(std::move(ix));
  ++st_.chunk_count;
  ++stats_.chunks;
  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
  return Status::Ok();
}

Status McapWriter::Flush() {
  if (!error_.ok()) return error_;
  if (closed_) return Status::Ok();
  if (Status st = EndChunk(); !st.ok()) return st;
  if (fdatasync(fd_) != 0 && errno != EINVAL) {
    return error_ = Status::DataLoss(path_ + ": " + std::strerror(errno));
  }
  return Status::Ok();
}

void McapWriter::ChunkIndexRecord(std::string& out, const mcap::ChunkIndex& ix) {
  std::string c;
  Out o(c);
  o.U64(ix.message_start_time);
  o.U64(ix.message_end_time);
  o.U64(ix.chunk_start_offset);
  o.U64(ix.chunk_length);
  o.U16U64Map(ix.message_index_offsets);
  o.U64(ix.message_index_length);
  o.Str(ix.compression);
  o.U64(ix.compressed_size);
  o.U64(ix.uncompressed_size);
  Record(out, mcap::kChunkIndex, c);
}

void McapWriter::StatisticsRecord(std::string& out) {
  st_.schema_count = static_cast<uint16_t>(schemas_.size());
  st_.channel_count = static_cast<uint32_t>(channels_.size());
  std::string c;
  Out o(c);
  o.U64(st_.message_count);
  o.U16(st_.schema_count);
  o.U32(st_.channel_count);
  o.U32(st_.attachment_count);
  o.U32(st_.metadata_count);
  o.U32(st_.chunk_count);
  o.U64(st_.message_start_time);
  o.U64(st_.message_end_time);
  o.U16U64Map(st_.channel_message_counts);
  Record(out, mcap::kStatistics, c);
}

Status McapWriter::WriteDataEnd() {
  std::string tail, content;
  Out d(content);
  d.U32(data_crc_);
  Record(tail, mcap::kDataEnd, content);
  return Emit(tail);
}

// The summary grouped by opcode, its offsets, the footer and the magic.
Status McapWriter::WriteSummary() {
  const uint64_t summary_start = offset_;
  std::string summary;
  struct Group {
    uint8_t op;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](uint8_t op, auto&& fill) {
    const size_t before = summary.size();
    fill();
    if (summary.size() > before) groups.push_back({op, summary_start + before, summary.size() - before});
  };
  group(mcap::kSchema, [&] {
    for (const mcap::Schema& s : schemas_) SchemaRecord(summary, s);
  });
  group(mcap::kChannel, [&] {
    for (const mcap::Channel& c : channels_) ChannelRecord(summary, c);
  });
  group(mcap::kChunkIndex, [&] {
    for (const mcap::ChunkIndex& ix : chunk_indexes_) ChunkIndexRecord(summary, ix);
  });
  group(mcap::kStatistics, [&] { StatisticsRecord(summary); });
  const uint64_t offsets_start = summary_start + summary.size();
  for (const Group& g : groups) {
    std::string c;
    Out o(c);
    o.U8(g.op);
    o.U64(g.start);
    o.U64(g.length);
    Record(summary, mcap::kSummaryOffset, c);
  }
  // The footer's CRC covers the summary, the offsets and the footer up to
  // its own CRC field.
  std::string footer;
  Out f(footer);
  f.U8(mcap::kFooter);
  f.U64(20);
  f.U64(summary.empty() ? 0 : summary_start);
  f.U64(groups.empty() ? 0 : offsets_start);
  const uint32_t crc = Crc32(Crc32(0, summary), footer);
  f.U32(crc);
  return Emit(summary + footer + std::string(mcap::kMagic, 8));
}

Status McapWriter::Close() {
  if (closed_) return error_;
  closed_ = true;
  Status st = error_.ok() ? EndChunk() : error_;
  if (st.ok()) st = WriteDataEnd();
  if (st.ok()) st = WriteSummary();
  if (st.ok() && fdatasync(fd_) != 0 && errno != EINVAL) st = Status::DataLoss(path_ + ": " + std::strerror(errno));
  if (::close(fd_) != 0 && st.ok()) st = Status::DataLoss(path_ + ": " + std::strerror(errno));
  fd_ = -1;
  if (!st.ok() && error_.ok()) error_ = st;
  return st;
}

}  // namespace flotilla::monitor
