// A host's files coming back to the launcher (deploy/launch/host_stream.h,
// deploy/launch/received_files.h): a large recording sent in frames through a
// pipe (what ssh gives the session) and written whole as it arrives, beside
// the same bytes copied through a pipe unframed, in the same command.
// Prints the throughput of both, their ratio, and the memory the framed
// path holds (its peak RSS beyond the baseline's), which must not grow
// with the file. Prints; asserts nothing.
//
//   build/default/tests/bench/host_files_bench [--mb 1024]
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "deploy/launch/host_stream.h"
#include "deploy/launch/received_files.h"

namespace {

namespace fs = std::filesystem;
using namespace flotilla;
using namespace flotilla::deploy;
using Clock = std::chrono::steady_clock;

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

bool WriteAll(int fd, const char* p, size_t n) {
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

void MakeFile(const fs::path& p, size_t mb) {
  std::FILE* f = std::fopen(p.c_str(), "wb");
  std::mt19937_64 rng(7);
  std::string block(1 << 20, '\0');
  for (size_t i = 0; i < mb; ++i) {
    for (size_t k = 0; k < block.size(); k += 8) {
      const uint64_t v = rng();
      std::memcpy(block.data() + k, &v, 8);
    }
    std::fwrite(block.data(), 1, block.size(), f);
  }
  std::fclose(f);
}

// The baseline: the file read in the same pieces, through a pipe, written
// out with the same 64 KiB reads.
double PlainCopy(const fs::path& from, const fs::path& to) {
  int p[2];
  if (pipe(p) != 0) return 0;
  const auto t0 = Clock::now();
  std::thread sender([&] {
    std::FILE* f = std::fopen(from.c_str(), "rb");
    std::string piece(kHostFilePartBytes, '\0');
    for (size_t n; (n = std::fread(piece.data(), 1, piece.size(), f)) > 0;) {
      if (!WriteAll(p[1], piece.data(), n)) break;
    }
    std::fclose(f);
    close(p[1]);
  });
  std::FILE* out = std::fopen(to.c_str(), "wb");
  char buf[65536];
  for (ssize_t n; (n = read(p[0], buf, sizeof buf)) > 0;) std::fwrite(buf, 1, static_cast<size_t>(n), out);
  std::fclose(out);
  sender.join();
  close(p[0]);
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The session's path: SendFileFrames into a pipe, HostStreamReader and
// ReceivedFiles out of it.
double Framed(const fs::path& from, const fs::path& run_dir, bool& whole) {
  int p[2];
  if (pipe(p) != 0) return 0;
  const auto t0 = Clock::now();
  std::thread sender([&] {
    (void)SendFileFrames(from.string(), "recording.mcap", kMaxHostFileBytes, kHostFilePartBytes,
                         [&](std::string_view bytes) { return WriteAll(p[1], bytes.data(), bytes.size()); });
    close(p[1]);
  });
  HostStreamReader reader("b");
  ReceivedFiles files("b", run_dir, {"recording.mcap"});
  char buf[65536];
  for (ssize_t n; (n = read(p[0], buf, sizeof buf)) > 0;) {
    auto events = reader.Feed(buf, static_cast<size_t>(n));
    if (!events.ok()) break;
    for (const HostEvent& e : *events) files.Take(e);
  }
  sender.join();
  close(p[0]);
  whole = files.error().ok() && files.written().size() == 1;
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  size_t mb = 1024;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--mb") mb = std::stoul(argv[i + 1]);
  }
  const fs::path dir = fs::temp_directory_path() / ("flotilla-host-files-bench-" + std::to_string(getpid()));
  fs::create_directories(dir / "run");
  MakeFile(dir / "recording.mcap", mb);
  // Three rounds, the two paths taken in turn; each path's median.
  const double rss0 = PeakRssMb();
  double rss1 = 0;
  std::vector<double> plain_s, framed_s;
  bool same = true;
  for (int round = 0; round < 3; ++round) {
    plain_s.push_back(PlainCopy(dir / "recording.mcap", dir / "copy"));
    fs::remove(dir / "copy");
    if (round == 0) rss1 = PeakRssMb();
    bool whole = false;
    framed_s.push_back(Framed(dir / "recording.mcap", dir / "run", whole));
    same = same && whole && fs::file_size(dir / "run" / "recording.mcap") == fs::file_size(dir / "recording.mcap");
    fs::remove(dir / "run" / "recording.mcap");
  }
  const double rss2 = PeakRssMb();
  std::sort(plain_s.begin(), plain_s.end());
  std::sort(framed_s.begin(), framed_s.end());
  const double plain = plain_s[1], framed = framed_s[1];
  std::printf("a %zu MB recording back through a pipe, in %zu MB frames (median of 3):\n", mb,
              kHostFilePartBytes >> 20);
  std::printf("  unframed copy   %7.1f MB/s  (%.2f s)\n", static_cast<double>(mb) / plain, plain);
  std::printf("  framed, written %7.1f MB/s  (%.2f s)  %s\n", static_cast<double>(mb) / framed, framed,
              same ? "whole" : "NOT WHOLE");
  std::printf("  ratio framed/unframed throughput %.2fx\n", plain / framed);
  std::printf("  peak memory: baseline +%.0f MB, framed +%.0f MB beyond it (file %zu MB)\n", rss1 - rss0,
              std::max(0.0, rss2 - rss1), mb);
  fs::remove_all(dir);
  return same ? 0 : 1;
}
