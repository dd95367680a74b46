// flotilla's MCAP writer and reader: round trips of random message streams
// (both compressions, many chunks), reads by time span, a file cut at every
// byte offset (a prefix comes back, never a crash), a corrupted chunk, and
// a recording written until the file size limit stops it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "monitor/mcap_reader.h"
#include "monitor/mcap_writer.h"

namespace flotilla::monitor {
namespace {

namespace fs = std::filesystem;

// The test's files, in a folder of its own that goes when the test binary ends.
struct TempDir {
  fs::path dir = fs::temp_directory_path() / ("flotilla-mcap-" + std::to_string(getpid()));
  TempDir() { fs::create_directories(dir); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

fs::path TempPath(const std::string& name) {
  static TempDir t;
  return t.dir / name;
}

struct Sent {
  uint16_t channel;
  uint32_t sequence;
  uint64_t log_time, publish_time;
  std::string data;
};

// Writes `n` random messages on 3 channels; returns them as sent.
std::vector<Sent> WriteRandom(const fs::path& path, int n, McapWriterOptions o, uint32_t seed, int max_bytes = 300) {
  auto w = McapWriter::Create(path.string(), o);
  EXPECT_TRUE(w.ok()) << w.status().message();
  const uint16_t s1 = (*w)->AddSchema("flotilla.Test", "protobuf", std::string("\x0a\x03\x61\x62\x63", 5));
  std::vector<uint16_t> ch = {(*w)->AddChannel(s1, "/a", "protobuf", {{"k", "v"}}),
                              (*w)->AddChannel(s1, "/b", "protobuf"), (*w)->AddChannel(0, "/raw", "")};
  std::mt19937 rng(seed);
  std::vector<Sent> sent;
  uint64_t t = 1000;
  for (int i = 0; i < n; ++i) {
    t += rng() % 50;
    Sent s{ch[rng() % ch.size()], static_cast<uint32_t>(i), t, t + 7, std::string(rng() % max_bytes, '\0')};
    for (char& c : s.data) c = static_cast<char>(rng());
    EXPECT_TRUE((*w)->Write(s.channel, s.sequence, s.log_time, s.publish_time, s.data).ok());
    sent.push_back(std::move(s));
  }
  EXPECT_TRUE((*w)->Close().ok());
  return sent;
}

std::vector<Sent> ReadAll(const McapReader& r) {
  std::vector<Sent> got;
  EXPECT_TRUE(r.ForEach([&](const mcap::Message& m) {
                 got.push_back({m.channel_id, m.sequence, m.log_time, m.publish_time, std::string(m.data)});
                 return true;
               }).ok());
  return got;
}

void ExpectSame(const std::vector<Sent>& a, const std::vector<Sent>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].channel, b[i].channel) << i;
    EXPECT_EQ(a[i].sequence, b[i].sequence) << i;
    EXPECT_EQ(a[i].log_time, b[i].log_time) << i;
    EXPECT_EQ(a[i].publish_time, b[i].publish_time) << i;
    EXPECT_EQ(a[i].data, b[i].data) << i;
  }
}

TEST(McapTest, RandomStreamsRoundTripThroughTheIndex) {
  for (McapCompression c : {McapCompression::kNone, McapCompression::kZstd}) {
    McapWriterOptions o;
    o.compression = c;
    o.chunk_bytes = 4096;  // many chunks
    const fs::path p = TempPath(c == McapCompression::kZstd ? "zstd.mcap" : "plain.mcap");
    const std::vector<Sent> sent = WriteRandom(p, 3000, o, 7);
    auto r = McapReader::Open(p.string());
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_TRUE((*r)->integrity().indexed);
    EXPECT_TRUE((*r)->integrity().complete);
    EXPECT_GT((*r)->chunks().size(), 20u);
    EXPECT_EQ((*r)->statistics().message_count, 3000u);
    EXPECT_EQ((*r)->channels().size(), 3u);
    EXPECT_EQ((*r)->channels().at(1).metadata.at("k"), "v");
    EXPECT_EQ((*r)->schemas().at(1).name, "flotilla.Test");
    ASSERT_TRUE((*r)->ChannelByTopic("/b").has_value());
    ExpectSame(ReadAll(**r), sent);
  }
}

TEST(McapTest, ASpanOfTimeComesInLogTimeOrderFromItsChunksOnly) {
  McapWriterOptions o;
  o.chunk_bytes = 2048;
  const fs::path p = TempPath("span.mcap");
  const std::vector<Sent> sent = WriteRandom(p, 2000, o, 11);
  auto r = McapReader::Open(p.string());
  ASSERT_TRUE(r.ok());
  const uint64_t t0 = sent[500].log_time, t1 = sent[900].log_time;
  std::vector<uint64_t> times;
  const std::set<uint16_t> only_a = {1};
  ASSERT_TRUE((*r)->Read(t0, t1, [&](const mcap::Message& m) {
                  times.push_back(m.log_time);
                  EXPECT_EQ(m.channel_id, 1);
                  return true;
                }, &only_a).ok());
  size_t want = 0;
  for (const Sent& s : sent) want += s.log_time >= t0 && s.log_time < t1 && s.channel == 1;
  EXPECT_EQ(times.size(), want);
  EXPECT_TRUE(std::is_sorted(times.begin(), times.end()));
}

// Every prefix of a small recording: opened without a crash, and what comes
// back is a prefix of what was written (whole chunks).
TEST(McapTest, AFileCutAtEveryByteGivesBackAPrefix) {
  McapWriterOptions o;
  o.chunk_bytes = 400;
  const fs::path p = TempPath("whole.mcap");
  const std::vector<Sent> sent = WriteRandom(p, 80, o, 3, 60);
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string whole = ss.str();
  const fs::path cut = TempPath("cut.mcap");
  size_t last = 0;
  for (size_t n = 0; n < whole.size(); ++n) {
    std::ofstream(cut, std::ios::binary | std::ios::trunc).write(whole.data(), static_cast<std::streamsize>(n));
    auto r = McapReader::Open(cut.string());
    if (n < 8) {
      EXPECT_FALSE(r.ok()) << n;
      continue;
    }
    ASSERT_TRUE(r.ok()) << n << ": " << r.status().message();
    const std::vector<Sent> got = ReadAll(**r);
    ASSERT_LE(got.size(), sent.size());
    for (size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i].data, sent[i].data) << "cut at " << n;
    EXPECT_GE(got.size(), last) << "a longer prefix never gives back less, cut at " << n;
    last = got.size();
    if (!(*r)->integrity().complete) {
      EXPECT_FALSE((*r)->integrity().what.empty());
      EXPECT_EQ((*r)->statistics().message_count, got.size());
    }
  }
  EXPECT_GT(last, 70u) << "nearly everything comes back from the longest cut";
}

TEST(McapTest, ACorruptChunkIsLeftOutAndSaidSo) {
  McapWriterOptions o;
  o.compression = McapCompression::kNone;
  o.chunk_bytes = 1024;
  const fs::path p = TempPath("corrupt.mcap");
  const std::vector<Sent> sent = WriteRandom(p, 200, o, 5);
  auto r = McapReader::Open(p.string());
  ASSERT_TRUE(r.ok());
  const mcap::ChunkIndex second = (*r)->chunks().at(1);
  r->reset();
  // Flip a byte inside the second chunk's records, and drop the summary.
  std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(static_cast<std::streamoff>(second.chunk_start_offset + second.chunk_length - 3));
  f.put('\x5a');
  f.close();
  fs::resize_file(p, second.chunk_start_offset + second.chunk_length + 200);
  auto s = McapReader::Open(p.string());
  ASSERT_TRUE(s.ok());
  EXPECT_FALSE((*s)->integrity().complete);
  EXPECT_EQ((*s)->integrity().chunks_dropped, 1u);
  const std::vector<Sent> got = ReadAll(**s);
  EXPECT_LT(got.size(), sent.size());
  EXPECT_GT(got.size(), 0u);
}

TEST(McapTest, NotAnMcapFileIsAClearError) {
  const fs::path p = TempPath("not.mcap");
  std::ofstream(p) << "hello, this is not MCAP at all\n";
  auto r = McapReader::Open(p.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not an MCAP file"), std::string::npos);
  auto missing = McapReader::Open(TempPath("missing.mcap").string());
  EXPECT_FALSE(missing.ok());
}

// The file size limit (as a full disk would) stops the writer with a clear
// error; what was written before it reads back.
TEST(McapTest, AFullDiskStopsTheWriterAndKeepsAReadablePrefix) {
  const fs::path p = TempPath("full.mcap");
  const pid_t child = fork();
  if (child == 0) {
    signal(SIGXFSZ, SIG_IGN);  // write() then fails with EFBIG, as with ENOSPC
    rlimit lim{64 * 1024, 64 * 1024};
    setrlimit(RLIMIT_FSIZE, &lim);
    McapWriterOptions o;
    o.compression = McapCompression::kNone;
    o.chunk_bytes = 4096;
    auto w = McapWriter::Create(p.string(), o);
    if (!w.ok()) _exit(10);
    const uint16_t ch = (*w)->AddChannel(0, "/x", "");
    Status st;
    for (int i = 0; i < 10000 && st.ok(); ++i) st = (*w)->Write(ch, i, i, i, std::string(100, 'x'));
    if (st.ok()) _exit(11);
    const bool clear = st.message().find("full.mcap") != std::string::npos && st.code() == Status::Code::kDataLoss;
    const bool sticks = !(*w)->Write(ch, 0, 0, 0, "y").ok();
    _exit(clear && sticks ? 0 : 12);
  }
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  auto r = McapReader::Open(p.string());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE((*r)->integrity().complete);
  EXPECT_GT((*r)->statistics().message_count, 400u) << "the chunks before the limit are kept";
}

}  // namespace
}  // namespace flotilla::monitor
