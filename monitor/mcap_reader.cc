#include "monitor/mcap_reader.h"

#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <deque>

#include "monitor/crc32.h"

namespace flotilla::monitor {

using mcap::In;

namespace {

constexpr uint64_t kRecordHead = 9;              // opcode + length
constexpr uint64_t kFooterBytes = kRecordHead + 20;
constexpr uint64_t kMaxChunk = 1ull << 30;      // what a chunk may claim to hold, uncompressed

// The fixed part of a chunk record, before its records.
struct ChunkHead {
  uint64_t start = 0, end = 0, uncompressed = 0;
  uint32_t crc = 0;
  std::string compression;
  std::string_view records;
};

bool ParseChunk(std::string_view content, ChunkHead& h) {
  In in(content);
  h.start = in.U64();
  h.end = in.U64();
  h.uncompressed = in.U64();
  h.crc = in.U32();
  h.compression = std::string(in.Str());
  h.records = in.Take(in.U64());
  return in.ok();
}

}  // namespace

McapReader::McapReader(std::string path, int fd, uint64_t size) : path_(std::move(path)), fd_(fd), size_(size) {
  integrity_.file_bytes = size;
}

McapReader::~McapReader() {
  if (fd_ >= 0) close(fd_);
}

bool McapReader::Pread(uint64_t at, uint64_t n, std::string& out) const {
  if (at > size_ || n > size_ - at) return false;
  out.resize(n);
  uint64_t got = 0;
  while (got < n) {
    const ssize_t r = pread(fd_, out.data() + got, n - got, static_cast<off_t>(at + got));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    got += static_cast<uint64_t>(r);
  }
  return true;
}

StatusOr<std::unique_ptr<McapReader>> McapReader::Open(const std::string& path) {
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status::NotFound(path + ": " + std::strerror(errno));
  struct stat sb {};
  if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
    close(fd);
    return Status::InvalidArgument(path + ": not a regular file");
  }
  std::unique_ptr<McapReader> r(new McapReader(path, fd, static_cast<uint64_t>(sb.st_size)));
  std::string head;
  if (!r->Pread(0, 8, head) || std::memcmp(head.data(), mcap::kMagic, 8) != 0) {
    return Status::InvalidArgument(path + ": not an MCAP file (no MCAP magic at its start)");
  }
  if (Status st = r->ReadSummary(); !st.ok()) {
    r->schemas_.clear();
    r->channels_.clear();
    r->chunks_.clear();
    r->stats_ = {};
    r->Scan();
    if (r->integrity_.what.empty()) r->integrity_.what = st.message();
  }
  return r;
}

Status McapReader::ReadSummary() {
  std::string tail;
  if (size_ < 8 + kRecordHead + kFooterBytes + 8 || !Pread(size_ - kFooterBytes - 8, kFooterBytes + 8, tail)) {
    return Status::DataLoss("it was cut short (no footer)");
  }
  if (std::memcmp(tail.data() + kFooterBytes, mcap::kMagic, 8) != 0 || static_cast<uint8_t>(tail[0]) != mcap::kFooter) {
    return Status::DataLoss("it was cut short (no footer)");
  }
  In f(std::string_view(tail).substr(1, kFooterBytes - 1));
  if (f.U64() != 20) return Status::DataLoss("its footer is malformed");
  const uint64_t summary_start = f.U64(), offsets_start = f.U64();
  const uint32_t crc = f.U32();
  const uint64_t footer_at = size_ - kFooterBytes - 8;
  if (summary_start == 0) return Status::DataLoss("it has no summary (no index)");
  if (summary_start >= footer_at || (offsets_start != 0 && (offsets_start < summary_start || offsets_start > footer_at))) {
    return Status::DataLoss("its footer points outside the file");
  }
  std::string summary;
  if (!Pread(summary_start, footer_at - summary_start, summary)) return Status::DataLoss("its summary cannot be read");
  if (crc != 0 && Crc32(Crc32(0, summary), std::string_view(tail).substr(0, 1 + 8 + 16)) != crc) {
    return Status::DataLoss("its summary fails its CRC");
  }
  In in(summary);
  bool have_stats = false;
  while (in.ok() && in.left() > 0) {
    const uint8_t op = in.U8();
    const std::string_view content = in.Take(in.U64());
    if (!in.ok()) break;
    if (op == mcap::kChunkIndex) {
      In c(content);
      mcap::ChunkIndex ix;
      ix.message_start_time = c.U64();
      ix.message_end_time = c.U64();
      ix.chunk_start_offset = c.U64();
      ix.chunk_length = c.U64();
      ix.message_index_offsets = c.U16U64Map();
      ix.message_index_length = c.U64();
      ix.compression = std::string(c.Str());
      ix.compressed_size = c.U64();
      ix.uncompressed_size = c.U64();
      if (!c.ok() || ix.chunk_start_offset >= summary_start || ix.chunk_length > summary_start - ix.chunk_start_offset) {
        return Status::DataLoss("a chunk index is malformed");
      }
      chunks_.push_back(std::move(ix));
    } else if (op == mcap::kStatistics) {
      In c(content);
      stats_.message_count = c.U64();
      stats_.schema_count = c.U16();
      stats_.channel_count = c.U32();
      stats_.attachment_count = c.U32();
      stats_.metadata_count = c.U32();
      stats_.chunk_count = c.U32();
      stats_.message_start_time = c.U64();
      stats_.message_end_time = c.U64();
      stats_.channel_message_counts = c.U16U64Map();
      if (!c.ok()) return Status::DataLoss("its statistics are malformed");
      have_stats = true;
    } else {
      Learn(op, content);
    }
  }
  if (!in.ok()) return Status::DataLoss("its summary is malformed");
  if (!have_stats) {
    stats_.chunk_count = static_cast<uint32_t>(chunks_.size());
    stats_.channel_count = static_cast<uint32_t>(channels_.size());
  }
  integrity_.indexed = true;
  integrity_.complete = true;
  return Status::Ok();
}

void McapReader::Learn(uint8_t op, std::string_view content) {
  In c(content);
  if (op == mcap::kSchema) {
    mcap::Schema s;
    s.id = c.U16();
    s.name = std::string(c.Str());
    s.encoding = std::string(c.Str());
    s.data = std::string(c.Str());
    if (c.ok() && s.id != 0) schemas_[s.id] = std::move(s);
  } else if (op == mcap::kChannel) {
    mcap::Channel ch;
    ch.id = c.U16();
    ch.schema_id = c.U16();
    ch.topic = std::string(c.Str());
    ch.message_encoding = std::string(c.Str());
    ch.metadata = c.StrMap();
    if (c.ok()) channels_[ch.id] = std::move(ch);
  }
}

// A chunk found by the scan: kept and indexed if it parses and its CRC
// holds, its schemas and channels learnt, its messages counted.
void McapReader::ScanChunk(uint64_t at, uint64_t len, const std::string& record) {
  ChunkHead h;
  mcap::ChunkIndex ix;
  ix.chunk_start_offset = at;
  ix.chunk_length = kRecordHead + len;
  if (!ParseChunk(record, h) || h.uncompressed > kMaxChunk) {
    ++integrity_.chunks_dropped;
    return;
  }
  ix.message_start_time = h.start;
  ix.message_end_time = h.end;
  ix.compression = h.compression;
  ix.compressed_size = h.records.size();
  ix.uncompressed_size = h.uncompressed;
  StatusOr<std::string> records = ChunkRecords(ix);
  if (!records.ok()) {
    ++integrity_.chunks_dropped;
    return;
  }
  In in(*records);
  while (in.ok() && in.left() > 0) {
    const uint8_t rop = in.U8();
    const std::string_view content = in.Take(in.U64());
    if (!in.ok()) break;
    if (rop == mcap::kSchema || rop == mcap::kChannel) Learn(rop, content);
    if (rop == mcap::kMessage) CountMessage(content);
  }
  chunks_.push_back(std::move(ix));
  ++stats_.chunk_count;
}

void McapReader::CountMessage(std::string_view content) {
  In m(content);
  const uint16_t ch = m.U16();
  m.U32();
  const uint64_t t = m.U64();
  if (!m.ok()) return;
  if (stats_.message_count == 0) stats_.message_start_time = stats_.message_end_time = t;
  stats_.message_start_time = std::min(stats_.message_start_time, t);
  stats_.message_end_time = std::max(stats_.message_end_time, t);
  ++stats_.message_count;
  ++stats_.channel_message_counts[ch];
}

// Reads the data section record by record: every complete chunk whose CRC
// holds is kept (and indexed here), the rest is counted as lost.
void McapReader::Scan() {
  uint64_t at = 8;
  std::string buf;
  bool data_end = false;
  auto lose = [&](uint64_t from, const std::string& why) {
    integrity_.bytes_lost = size_ - from;
    integrity_.what = why;
  };
  while (at < size_) {
    if (!Pread(at, kRecordHead, buf)) {
      lose(at, "it was cut short (in a record's head)");
      break;
    }
    const uint8_t op = static_cast<uint8_t>(buf[0]);
    uint64_t len = 0;
    std::memcpy(&len, buf.data() + 1, 8);
    if (op == 0 || len > size_ - at - kRecordHead) {
      lose(at, op == 0 ? "it holds a malformed record" : "it was cut short (in a record)");
      break;
    }
    if (op == mcap::kDataEnd || op == mcap::kFooter) {
      data_end = true;
      break;
    }
    if (op == mcap::kSchema || op == mcap::kChannel || op == mcap::kChunk) {
      if (!Pread(at + kRecordHead, len, buf)) {
        lose(at, "it cannot be read");
        break;
      }
    }
    if (op == mcap::kSchema || op == mcap::kChannel) Learn(op, buf);
    if (op == mcap::kChunk) ScanChunk(at, len, buf);
    at += kRecordHead + len;
  }
  stats_.channel_count = static_cast<uint32_t>(channels_.size());
  stats_.schema_count = static_cast<uint16_t>(schemas_.size());
  if (data_end && integrity_.chunks_dropped == 0 && integrity_.what.empty()) {
    integrity_.what = "its index (summary) is missing or damaged; every message is there, found by a scan";
  }
  if (integrity_.chunks_dropped > 0 && integrity_.what.empty()) {
    integrity_.what = std::to_string(integrity_.chunks_dropped) + " chunk(s) failed their CRC and were left out";
  }
}

StatusOr<std::string> McapReader::ChunkRecords(const mcap::ChunkIndex& ix) const {
  std::string rec;
  if (ix.chunk_length < kRecordHead || !Pread(ix.chunk_start_offset, ix.chunk_length, rec) ||
      static_cast<uint8_t>(rec[0]) != mcap::kChunk) {
    return Status::DataLoss(path_ + ": a chunk index points at no chunk");
  }
  ChunkHead h;
  if (!ParseChunk(std::string_view(rec).substr(kRecordHead), h) || h.uncompressed > kMaxChunk) {
    return Status::DataLoss(path_ + ": a malformed chunk at byte " + std::to_string(ix.chunk_start_offset));
  }
  std::string out;
  if (h.compression.empty()) {
    out = std::string(h.records);
  } else if (h.compression == "zstd") {
    out.resize(h.uncompressed);
    const size_t n = ZSTD_decompress(out.data(), out.size(), h.records.data(), h.records.size());
    if (ZSTD_isError(n) || n != h.uncompressed) {
      return Status::DataLoss(path_ + ": a chunk at byte " + std::to_string(ix.chunk_start_offset) + " does not decompress");
    }
  } else {
    return Status::InvalidArgument(path_ + ": chunks compressed with \"" + h.compression + "\" are not supported (zstd or none)");
  }
  if (out.size() != h.uncompressed || (h.crc != 0 && Crc32(0, out) != h.crc)) {
    return Status::DataLoss(path_ + ": a chunk at byte " + std::to_string(ix.chunk_start_offset) + " fails its CRC");
  }
  return out;
}

void McapReader::ParseRecords(std::string_view records, bool, const Visit* f, bool* stop) const {
  In in(records);
  while (in.ok() && in.left() > 0 && !*stop) {
    const uint8_t op = in.U8();
    const std::string_view content = in.Take(in.U64());
    if (!in.ok() || op != mcap::kMessage) continue;
    In m(content);
    mcap::Message msg;
    msg.channel_id = m.U16();
    msg.sequence = m.U32();
    msg.log_time = m.U64();
    msg.publish_time = m.U64();
    msg.data = m.Rest();
    if (m.ok() && !(*f)(msg)) *stop = true;
  }
}

std::shared_ptr<const std::string> McapReader::Cached(const mcap::ChunkIndex& ix, Status* st) const {
  for (const auto& [at, records] : cache_) {
    if (at == ix.chunk_start_offset) return records;
  }
  auto r = ChunkRecords(ix);
  if (!r.ok()) {
    *st = r.status();
    return nullptr;
  }
  auto records = std::make_shared<const std::string>(std::move(r).value());
  cache_.emplace_back(ix.chunk_start_offset, records);
  if (cache_.size() > 4) cache_.pop_front();
  return records;
}

Status McapReader::ForEach(const Visit& f) const {
  bool stop = false;
  for (const mcap::ChunkIndex& ix : chunks_) {
    auto r = ChunkRecords(ix);
    if (!r.ok()) return r.status();
    ParseRecords(*r, true, &f, &stop);
    if (stop) break;
  }
  return Status::Ok();
}

Status McapReader::Read(uint64_t start, uint64_t end, const Visit& f, const std::set<uint16_t>* channels) const {
  std::vector<std::shared_ptr<const std::string>> held;  // messages point into these
  struct Item {
    uint64_t t;
    size_t order;
    mcap::Message m;
  };
  std::vector<Item> items;
  for (const mcap::ChunkIndex& ix : chunks_) {
    if (ix.message_end_time < start || ix.message_start_time >= end) continue;
    Status st;
    auto records = Cached(ix, &st);
    if (!records) return st;
    held.push_back(records);
    bool stop = false;
    const Visit collect = [&](const mcap::Message& m) {
      if (m.log_time >= start && m.log_time < end && (!channels || channels->count(m.channel_id))) {
        items.push_back({m.log_time, items.size(), m});
      }
      return true;
    };
    ParseRecords(*held.back(), true, &collect, &stop);
  }
  std::sort(items.begin(), items.end(),
            [](const Item& a, const Item& b) { return a.t != b.t ? a.t < b.t : a.order < b.order; });
  for (const Item& it : items) {
    if (!f(it.m)) break;
  }
  return Status::Ok();
}

std::optional<uint16_t> McapReader::ChannelByTopic(const std::string& topic) const {
  for (const auto& [id, c] : channels_) {
    if (c.topic == topic) return id;
  }
  return std::nullopt;
}

}  // namespace flotilla::monitor
