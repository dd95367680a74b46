// MCAP (mcap.dev/spec, major version 0): the records flotilla writes and
// reads, and their little-endian encoding. No MCAP library is packaged in
// Debian; this follows the specification (monitor/mcap_writer.h writes
// chunked, indexed files with CRCs and optional zstd; mcap_reader.h reads
// them, through the index or, for a file cut short, by a scan that
// recovers every complete chunk).
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace flotilla::monitor::mcap {

inline constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

struct Schema {
  uint16_t id = 0;
  std::string name, encoding, data;
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0, publish_time = 0;  // ns
  std::string_view data;                     // valid during the callback only
};

struct ChunkIndex {
  uint64_t message_start_time = 0, message_end_time = 0;
  uint64_t chunk_start_offset = 0, chunk_length = 0;
  std::map<uint16_t, uint64_t> message_index_offsets;
  uint64_t message_index_length = 0;
  std::string compression;
  uint64_t compressed_size = 0, uncompressed_size = 0;
};

struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  uint64_t message_start_time = 0, message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

// Appends little-endian fields to a record's content.
class Out {
 public:
  explicit Out(std::string& b) : b_(b) {}
  void U8(uint8_t v) { b_.push_back(static_cast<char>(v)); }
  void U16(uint16_t v) { Raw(&v, 2); }
  void U32(uint32_t v) { Raw(&v, 4); }
  void U64(uint64_t v) { Raw(&v, 8); }
  void Str(std::string_view s) {
    U32(static_cast<uint32_t>(s.size()));
    b_.append(s);
  }
  void Bytes(std::string_view s) { b_.append(s); }
  void StrMap(const std::map<std::string, std::string>& m) {
    std::string body;
    Out o(body);
    for (const auto& [k, v] : m) {
      o.Str(k);
      o.Str(v);
    }
    Str(body);
  }
  void U16U64Map(const std::map<uint16_t, uint64_t>& m) {
    U32(static_cast<uint32_t>(m.size() * 10));
    for (const auto& [k, v] : m) {
      U16(k);
      U64(v);
    }
  }

 private:
  // The hosts flotilla runs on are little-endian (x86-64, ARM64 Linux).
  void Raw(const void* p, size_t n) { b_.append(static_cast<const char*>(p), n); }
  std::string& b_;
};

// Reads little-endian fields from a record's content; every read checks
// the bounds (ok() turns false, values read as zero, past a short record).
class In {
 public:
  explicit In(std::string_view b) : b_(b) {}
  bool ok() const { return ok_; }
  size_t left() const { return b_.size() - at_; }
  uint8_t U8() { return Fixed<uint8_t>(); }
  uint16_t U16() { return Fixed<uint16_t>(); }
  uint32_t U32() { return Fixed<uint32_t>(); }
  uint64_t U64() { return Fixed<uint64_t>(); }
  std::string_view Take(uint64_t n) {
    if (!ok_ || n > left()) {
      ok_ = false;
      return {};
    }
    std::string_view v = b_.substr(at_, n);
    at_ += n;
    return v;
  }
  std::string_view Str() { return Take(U32()); }
  std::string_view Rest() { return Take(left()); }
  std::map<std::string, std::string> StrMap() {
    In m(Take(U32()));
    std::map<std::string, std::string> out;
    while (ok_ && m.ok() && m.left() > 0) {
      std::string k(m.Str());
      std::string v(m.Str());
      if (m.ok()) out[k] = v;
    }
    ok_ = ok_ && m.ok();
    return out;
  }
  std::map<uint16_t, uint64_t> U16U64Map() {
    In m(Take(U32()));
    std::map<uint16_t, uint64_t> out;
    while (ok_ && m.ok() && m.left() >= 10) {
      const uint16_t k = m.U16();
      out[k] = m.U64();
    }
    ok_ = ok_ && m.ok() && m.left() == 0;
    return out;
  }

 private:
  template <typename T>
  T Fixed() {
    T v{};
    if (!ok_ || sizeof(T) > left()) {
      ok_ = false;
      return v;
    }
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string_view b_;
  size_t at_ = 0;
  bool ok_ = true;
};

}  // namespace flotilla::monitor::mcap
