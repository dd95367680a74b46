// A host's files as they come back to the launcher: a file larger than a
// frame sent in pieces (read as it is sent) and written whole as it
// arrives; a stream cut mid-file, a full disk, a stranger's file or one
// already there leave nothing half-written and nothing overwritten.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <string_view>

#include "deploy/io/atomic_file.h"
#include "deploy/launch/host_stream.h"
#include "deploy/launch/received_files.h"
#include "tests/deploy/flotilla_process.h"
#include "tests/deploy/host_stream_testing.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;

fs::path Fresh(const std::string& name) {
  const fs::path d = fs::path(testing::TempDir()) / ("received-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Bytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng());
  return s;
}

void Put(const fs::path& p, const std::string& content) { std::ofstream(p, std::ios::binary) << content; }

// What a host says of one file, framed `part` bytes at a time.
std::string Said(const fs::path& file, const std::string& name, uint64_t max, size_t part) {
  std::string said;
  const Status st = SendFileFrames(file.string(), name, max, part, [&](std::string_view f) {
    said += f;
    return true;
  });
  EXPECT_TRUE(st.ok()) << st;
  return said;
}

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

std::vector<HostEvent> Read(const std::string& said, size_t piece) {
  HostStreamReader r("b");
  return FeedInPieces(r, said, piece);
}

std::vector<std::string> Listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(ReceivedFilesTest, AFileLargerThanAFrameComesInPiecesAndIsWrittenWhole) {
  const fs::path host = Fresh("big-host"), run = Fresh("big-run");
  // 100,000 bytes in pieces of 4,096: 24 parts and the last piece, 1,696 bytes.
  const std::string content = Bytes(100000, 1);
  Put(host / "recording.mcap", content);
  const std::string said = Said(host / "recording.mcap", "recording.mcap", kMaxHostFileBytes, 4096);
  EXPECT_EQ(Count(said, "part recording.mcap 4096\n"), 24u);
  EXPECT_EQ(Count(said, "file recording.mcap 1696\n"), 1u);
  // Read in 777-byte pieces: its bytes come out as they arrive, never a
  // frame held whole; the last event ends the file.
  const std::vector<HostEvent> events = Read(said, 777);
  std::string got;
  for (size_t i = 0; i < events.size(); ++i) {
    EXPECT_EQ(events[i].kind, i + 1 < events.size() ? HostEvent::Kind::kPart : HostEvent::Kind::kFile);
    EXPECT_LE(events[i].content.size(), 777u);
    got += events[i].content;
  }
  EXPECT_EQ(got, content);

  ReceivedFiles files("b", run, {"recording.mcap", "agent-3.log"});
  for (size_t i = 0; i < events.size(); ++i) {
    files.Take(events[i]);
    // Until its last piece nothing is there under its name.
    if (i + 1 < events.size()) {
      EXPECT_FALSE(fs::exists(run / "recording.mcap"));
    }
  }
  EXPECT_TRUE(files.error().ok()) << files.error();
  EXPECT_FALSE(files.mid_file());
  EXPECT_EQ(files.written(), (std::vector<std::string>{"recording.mcap"}));
  EXPECT_EQ(testing::Slurp((run / "recording.mcap").string()), content);
  EXPECT_EQ(Listing(run), (std::vector<std::string>{"recording.mcap"}));  // no temporary file left
}

TEST(ReceivedFilesTest, TheEdgesOfAPieceAnEmptyFileAndALogsStart) {
  const fs::path host = Fresh("edges");
  Put(host / "exact", Bytes(8192, 2));
  const std::string exact = Said(host / "exact", "exact", kMaxHostFileBytes, 4096);
  // A part and the last piece, never an empty last frame.
  EXPECT_EQ(Count(exact, "part exact 4096\n") + Count(exact, "file exact 4096\n"), 2u);
  std::vector<HostEvent> e = Read(exact, 1 << 20);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].kind, HostEvent::Kind::kPart);
  EXPECT_EQ(e[1].kind, HostEvent::Kind::kFile);
  EXPECT_EQ(e[1].content.size(), 4096u);
  Put(host / "empty", "");
  e = Read(Said(host / "empty", "empty", kMaxHostFileBytes, 4096), 1000);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].kind, HostEvent::Kind::kFile);
  EXPECT_EQ(e[0].content, "");
  const std::string log = Bytes(10000, 3);
  Put(host / "agent-1.log", log);
  e = Read(Said(host / "agent-1.log", "agent-1.log", 3000, 1024), 1 << 20);
  std::string got;
  for (const HostEvent& x : e) got += x.content;
  EXPECT_EQ(got, log.substr(0, 3000));
  EXPECT_EQ(e.back().kind, HostEvent::Kind::kFile);
  // A small file in one frame comes out whole, whatever the pieces it is read in.
  e = Read(FileFrame("monitor.url", "http://127.0.0.1:8080/\n"), 3);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].content, "http://127.0.0.1:8080/\n");
  // A file that is not there sends nothing.
  std::string said;
  const Status st = SendFileFrames((host / "gone").string(), "gone", 10, 10, [&](std::string_view f) {
    said += f;
    return true;
  });
  EXPECT_EQ(st.code(), Status::Code::kNotFound);
  EXPECT_EQ(said, "");
}

TEST(ReceivedFilesTest, PiecesOfOneFileAreNeitherInterleavedNorBeyondTheBound) {
  for (const std::string& bad :
       {PartFrame("a.log", "x") + FileFrame("b.log", "y"), PartFrame("a.log", "x") + std::string(kDoneLine),
        PartFrame("a.log", "x") + StartedLine("agent-1", 5)}) {
    HostStreamReader r("b");
    auto e = r.Feed(bad.data(), bad.size());
    ASSERT_FALSE(e.ok()) << bad;
    EXPECT_NE(e.status().message().find("before the last piece of a.log"), std::string::npos) << e.status();
  }
  HostStreamReader r("b", 10);
  const std::string big = PartFrame("r.mcap", "123456") + FileFrame("r.mcap", "123456");
  auto e = r.Feed(big.data(), big.size());
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("a file longer than 10 bytes"), std::string::npos) << e.status();
  // The bound is a file's: the next file counts from nothing.
  HostStreamReader ok("b", 10);
  const std::string two = PartFrame("r.mcap", "12345") + FileFrame("r.mcap", "12345") + FileFrame("s.mcap", "1234567");
  auto fine = ok.Feed(two.data(), two.size());
  ASSERT_TRUE(fine.ok()) << fine.status();
  EXPECT_EQ(fine->size(), 3u);
}

TEST(ReceivedFilesTest, ACutStreamAStrangersFileOrOneThereAlreadyLeaveNothingHalfWritten) {
  const fs::path run = Fresh("refused");
  Put(run / "agent-0.log", "the launcher's own");
  ReceivedFiles files("b", run, {"recording.mcap", "agent-0.log", "agent-3.log"});
  HostEvent part{HostEvent::Kind::kPart, "recording.mcap", 0, -1, 0, "first half"};
  files.Take(part);
  EXPECT_TRUE(files.mid_file());
  // A stranger's file, in pieces: skipped whole; one that is there: kept.
  ReceivedFiles others("b", run, {"agent-3.log", "agent-0.log"});
  others.Take({HostEvent::Kind::kPart, "evil.sh", 0, -1, 0, "rm -rf"});
  others.Take({HostEvent::Kind::kFile, "evil.sh", 0, -1, 0, " /"});
  others.Take({HostEvent::Kind::kFile, "agent-0.log", 0, -1, 0, "a host's"});
  others.Take({HostEvent::Kind::kFile, "agent-3.log", 0, -1, 0, "agent 3"});
  EXPECT_EQ(others.written(), (std::vector<std::string>{"agent-3.log"}));
  EXPECT_EQ(testing::Slurp((run / "agent-0.log").string()), "the launcher's own");
  EXPECT_TRUE(others.error().ok());
  {
    ReceivedFiles gone = std::move(files);  // the session ended mid-file
  }
  EXPECT_EQ(Listing(run), (std::vector<std::string>{"agent-0.log", "agent-3.log"}));

  // A folder that cannot take it: an error, and nothing there.
  ReceivedFiles nowhere("b", run / "missing", {"recording.mcap"});
  nowhere.Take({HostEvent::Kind::kPart, "recording.mcap", 0, -1, 0, "x"});
  nowhere.Take({HostEvent::Kind::kFile, "recording.mcap", 0, -1, 0, "y"});
  EXPECT_EQ(nowhere.error().code(), Status::Code::kDataLoss);
  EXPECT_TRUE(nowhere.written().empty());
  EXPECT_FALSE(fs::exists(run / "missing"));
}

// The writer a piece at a time: whole on Commit, nothing before, nothing
// when dropped.
TEST(AtomicFileWriterTest, IsThereWholeOnCommitAndNotAtAllOtherwise) {
  const fs::path dir = Fresh("writer");
  {
    auto w = AtomicFileWriter::Open((dir / "a").string());
    ASSERT_TRUE(w.ok()) << w.status();
    ASSERT_TRUE(w->Append("one ").ok());
    ASSERT_TRUE(w->Append("two").ok());
    EXPECT_FALSE(fs::exists(dir / "a"));
    EXPECT_EQ(w->size(), 7u);
    ASSERT_TRUE(w->Commit().ok());
    EXPECT_FALSE(w->Append("more").ok());  // it has ended
  }
  EXPECT_EQ(testing::Slurp((dir / "a").string()), "one two");
  {
    auto w = AtomicFileWriter::Open((dir / "b").string());
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE(w->Append("half").ok());
  }
  EXPECT_EQ(Listing(dir), (std::vector<std::string>{"a"}));
  ASSERT_TRUE(WriteFileAtomically((dir / "key").string(), "k", FileAccess::kOwnerOnly).ok());
  EXPECT_EQ(fs::status(dir / "key").permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
}

}  // namespace
}  // namespace flotilla::deploy
