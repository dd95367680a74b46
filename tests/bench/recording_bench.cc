// Recordings' figures. Prints; asserts nothing. Each beside a baseline
// taken in the same command:
//   1. the MCAP writer on one core (messages/s, MB/s), with and without
//      zstd, beside write() of the same payload bytes unframed;
//   2. a large recording (1,000 robots for a simulated hour: statuses,
//      rule events, poses at 10 Hz, snapshots; written by the recorder):
//      seek times to random moments (snapshot + the span after it), beside
//      one chunk read, and the replay's scene rate at 20x through the
//      tracker;
//   3. recording beside a 100-process swarm: the run's hop latency and
//      CPU with and without the recorder, in one command.
//
//   taskset -c 1 build/default/tests/bench/recording_bench [--quick]   (--quick: a smaller recording, no swarm)
#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "deploy/io/target_io.h"
#include "monitor/mcap_reader.h"
#include "monitor/mcap_writer.h"
#include "monitor/recorder.h"
#include "monitor/replay.h"
#include "monitor/scene.h"
#include "monitor/tracker.h"
#include "monitor/observations.h"
#include "synth/synthesis.h"
#include "synth/target.h"
#include "world/yield_stats.h"

namespace {

namespace fs = std::filesystem;
using namespace flotilla;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

fs::path Temp(const std::string& name) { return fs::temp_directory_path() / ("flotilla-rec-bench-" + std::to_string(getpid()) + "-" + name); }

// 1. The writer on random payloads of recording-like sizes.
void WriterThroughput() {
  std::mt19937 rng(1);
  std::vector<std::string> payloads;
  size_t bytes = 0;
  for (int i = 0; i < 400000; ++i) {
    // Robot statuses (~40 B) and pose blocks (~800 B), one pose block in ten;
    // poses' doubles are noisy, labels and counters compress well.
    std::string p(i % 10 == 0 ? 800 : 40, '\0');
    for (size_t k = 0; k < p.size(); ++k) p[k] = static_cast<char>(i % 10 == 0 ? rng() : (k % 7 == 0 ? rng() & 3 : 0));
    bytes += p.size();
    payloads.push_back(std::move(p));
  }
  // Baseline: the payload bytes written as they are.
  const fs::path raw = Temp("raw.bin");
  const auto r0 = Clock::now();
  {
    const int fd = open(raw.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::string buf;
    for (const std::string& p : payloads) {
      buf += p;
      if (buf.size() > (1 << 20)) {
        if (write(fd, buf.data(), buf.size()) < 0) break;
        buf.clear();
      }
    }
    if (write(fd, buf.data(), buf.size()) < 0) std::perror("write");
    fdatasync(fd);
    close(fd);
  }
  const double raw_s = Seconds(r0, Clock::now());
  std::printf("1. writer, %zu messages (%.1f MB of payload), one core\n", payloads.size(), static_cast<double>(bytes) / 1e6);
  std::printf("   write() of the bytes alone: %.0f MB/s (the baseline)\n", static_cast<double>(bytes) / 1e6 / raw_s);
  for (monitor::McapCompression c : {monitor::McapCompression::kNone, monitor::McapCompression::kZstd}) {
    monitor::McapWriterOptions o;
    o.compression = c;
    const fs::path p = Temp("w.mcap");
    const auto t0 = Clock::now();
    auto w = monitor::McapWriter::Create(p.string(), o);
    if (!w.ok()) return;
    const uint16_t ch = (*w)->AddChannel((*w)->AddSchema("x", "protobuf", ""), "/x", "protobuf");
    uint64_t t = 0;
    for (const std::string& m : payloads) {
      if (!(*w)->Write(ch, 0, t, t, m).ok()) break;
      t += 1000;
    }
    if (!(*w)->Close().ok()) return;
    const double s = Seconds(t0, Clock::now());
    std::printf("   MCAP %-4s: %.2f M messages/s, %.0f MB/s of payload (%.2fx the baseline), file %.1f MB\n",
                c == monitor::McapCompression::kZstd ? "zstd" : "none", static_cast<double>(payloads.size()) / s / 1e6,
                static_cast<double>(bytes) / 1e6 / s, raw_s / s, static_cast<double>(fs::file_size(p)) / 1e6);
    fs::remove(p);
  }
  fs::remove(raw);
}

// 2. A large recording, written by the recorder from synthetic batches
// shaped like a 1,000-robot tank run.
struct Large {
  fs::path path;
  monitor::RunDescription desc;
};

Large MakeLarge(int robots, double hours) {
  Large L;
  const synth::Target target = *deploy::LoadTarget(std::string(FLOTILLA_SOURCE_DIR) + "/deploy/targets/chain6.textproto");
  auto s = synth::Synthesize(target, synth::SynthOptions{});
  L.desc.ruleset = s->ruleset;
  L.desc.target = target;
  L.desc.modules = robots;
  L.desc.spatial = true;
  L.desc.tank_radius_m = 0.6 * std::sqrt(robots / 24.0);
  L.desc.module_side_m = 0.035;
  pb::RunPlan plan;
  plan.set_modules(static_cast<uint32_t>(robots));
  plan.set_real_time_factor(1);
  plan.SerializeToString(&L.desc.plan);
  L.path = Temp("large.mcap");
  monitor::RecorderOptions ro;
  ro.path = L.path.string();
  auto rec = monitor::Recorder::Create(ro, L.desc, L.desc.plan);
  if (!rec.ok()) {
    std::printf("   cannot record: %s\n", rec.status().message().c_str());
    return L;
  }
  monitor::Tracker tracker(L.desc.ruleset, L.desc.target, robots);
  std::mt19937 rng(3);
  std::normal_distribution<double> step(0, 0.01);
  std::vector<double> x(robots), y(robots), yaw(robots);
  for (int i = 0; i < robots; ++i) x[i] = step(rng) * 100, y[i] = step(rng) * 100;
  const int64_t ticks = static_cast<int64_t>(hours * 3600 * 10);  // 10 Hz
  int64_t wall = 0;
  uint64_t seq = 0;
  for (int64_t k = 0; k < ticks; ++k) {
    const int64_t sim = k * 100'000'000;
    monitor::BusBatch b;
    b.wall_ns = wall;
    b.unix_ns = wall;
    wall += 100'000'000;  // a wall second of recording per ten ticks: a snapshot each second
    for (int r = 0; r < robots; r += 32) {
      pb::PoseBlock& p = b.poses.emplace_back();
      p.set_first_robot(static_cast<uint32_t>(r));
      p.set_sim_time_ns(sim);
      for (int j = r; j < std::min(robots, r + 32); ++j) {
        x[j] += step(rng);
        y[j] += step(rng);
        yaw[j] += step(rng);
        p.add_x_m(x[j]);
        p.add_y_m(y[j]);
        p.add_yaw_rad(yaw[j]);
      }
    }
    for (int j = 0; j < robots / 50; ++j) {  // statuses of a few robots each tick
      pb::RobotStatus& st = b.statuses.emplace_back();
      st.set_robot_id(static_cast<uint32_t>(rng() % robots));
      st.set_label_a(rng() % 10);
      st.set_sim_time_ns(sim);
      st.set_seq(++seq);
    }
    if (k % 50 == 0) {
      pb::WorldStatus& w = b.worlds.emplace_back();
      w.set_sim_time_ns(sim);
      w.set_state(1);
      w.set_robots_alive(static_cast<uint32_t>(robots));
    }
    if (k % 7 == 0) {
      pb::RuleEvent& e = b.events.emplace_back();
      e.set_robot(static_cast<uint32_t>(rng() % robots));
      e.set_kind(1);
      e.set_sim_time_ns(sim);
    }
    for (const pb::RobotStatus& st : b.statuses) tracker.OnRobotStatus(monitor::ToObs(st));
    if (!(*rec)->Record(b, &tracker).ok()) break;
  }
  if (Status st = (*rec)->Close(); !st.ok()) std::printf("   %s\n", st.message().c_str());
  return L;
}

void Seeks(const Large& L) {
  auto reader = monitor::McapReader::Open(L.path.string());
  if (!reader.ok()) return;
  const double end_s = static_cast<double>((*reader)->statistics().message_end_time) * 1e-9;
  const size_t chunks = (*reader)->chunks().size();
  std::printf("2. a recording of %d robots, %.0f s simulated: %.0f MiB, %zu chunks, %llu messages\n", L.desc.modules,
              end_s, static_cast<double>(fs::file_size(L.path)) / (1 << 20), chunks,
              static_cast<unsigned long long>((*reader)->statistics().message_count));
  // Baseline: one chunk read and decompressed.
  std::vector<double> one;
  for (int i = 0; i < 20; ++i) {
    const auto t0 = Clock::now();
    size_t n = 0;
    const auto& ix = (*reader)->chunks()[(i * 7919) % chunks];
    const Status st = (*reader)->Read(ix.message_start_time, ix.message_end_time + 1, [&](const monitor::mcap::Message&) {
      ++n;
      return true;
    });
    if (!st.ok()) std::printf("   %s\n", st.message().c_str());
    one.push_back(Seconds(t0, Clock::now()) * 1e3);
  }
  int64_t fake_now = 0;
  monitor::ReplayOptions o;
  o.now = [&] { return fake_now; };
  o.start_paused = true;
  auto replay = monitor::Replay::Open(std::move(reader).value(), 1, o);
  if (!replay.ok()) return;
  std::mt19937 rng(5);
  std::vector<double> seek_ms;
  for (int i = 0; i < 40; ++i) {
    const double t = std::uniform_real_distribution<double>(0, end_s)(rng);
    const auto t0 = Clock::now();
    (*replay)->Seek(t);
    monitor::BusBatch a, b;
    (*replay)->Poll(0, a);  // the snapshot
    (*replay)->Poll(0, b);  // the span after it
    seek_ms.push_back(Seconds(t0, Clock::now()) * 1e3);
  }
  std::printf("   seek to a random moment (snapshot, then the span after it): p50 %.1f ms, max %.1f ms; "
              "one chunk read alone p50 %.1f ms (the baseline)\n",
              world::Quantile(seek_ms, 0.5), *std::max_element(seek_ms.begin(), seek_ms.end()),
              world::Quantile(one, 0.5));
  // Replay frame rate: playing at 20x, scenes made as the monitor does (30/s at most).
  monitor::Tracker tracker(L.desc.ruleset, L.desc.target, L.desc.modules);
  (*replay)->Seek(end_s / 2);
  (*replay)->SetSpeed(20);
  (*replay)->Play();
  monitor::PoseState poses;
  std::shared_ptr<const monitor::Scene> last;
  const auto t0 = Clock::now();
  int scenes = 0;
  uint64_t seq = 0;
  while (Seconds(t0, Clock::now()) < 5 && (*replay)->timeline()->playing) {
    fake_now += 33'333'333;  // a frame of wall time each
    monitor::BusBatch b;
    (*replay)->Poll(0, b);
    for (const pb::RobotStatus& s : b.statuses) tracker.OnRobotStatus(monitor::ToObs(s));
    for (const pb::PoseBlock& p : b.poses) {
      tracker.OnPoses(static_cast<int>(p.first_robot()), {p.x_m().data(), static_cast<size_t>(p.x_m_size())},
                      {p.y_m().data(), static_cast<size_t>(p.y_m_size())},
                      {p.yaw_rad().data(), static_cast<size_t>(p.yaw_rad_size())});
    }
    ++poses.seq;
    last = monitor::MakeScene(tracker, L.desc, {}, poses, 1, nullptr, last.get(), ++seq, fake_now);
    ++scenes;
  }
  std::printf("   replay at 20x through the tracker and the scene (a frame's 0.67 s of simulated time each): "
              "%.0f scenes/s on one core (the dashboard asks 30)\n",
              scenes / Seconds(t0, Clock::now()));
}

// 3. The recorder beside a 100-process swarm.
double ChildCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

void Beside(bool record) {
  const fs::path dir = Temp(record ? "swarm-rec" : "swarm-norec");
  const double cpu0 = ChildCpuSeconds();
  const std::string cmd = std::string(FLOTILLA_BIN) + " run " + FLOTILLA_SOURCE_DIR +
                          "/deploy/scenarios/swarm_chain.textproto --modules 100 --rtf 50 --wall-limit 40 "
                          "--domain 28 --format json --out " + dir.string() + (record ? "" : " --no-record") +
                          " > /dev/null 2>&1";
  if (std::system(cmd.c_str()) == -1) return;
  const double cpu = ChildCpuSeconds() - cpu0;
  std::ifstream in(dir / "summary.json");
  if (!in) {
    std::printf("   %s: no summary\n", record ? "recorded" : "not recorded");
    return;
  }
  const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  const nlohmann::json& hop = s["link"]["hop_excess_wall_s"];
  std::printf("   %-14s hop beyond the emulated delay p50 %.0f us, p99 %.2f ms; CPU of every process %.1f s; %s\n",
              record ? "recorded:" : "not recorded:", hop.value("p50", 0.0) * 1e6, hop.value("p99", 0.0) * 1e3, cpu,
              record ? (std::to_string(s["recording"].value("message_count", 0)) + " messages, " +
                        std::to_string(s["recording"].value("bytes", 0) / 1024) + " KiB")
                           .c_str()
                     : "");
  fs::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  WriterThroughput();
  const Large L = MakeLarge(1000, quick ? 0.05 : 1.0);
  Seeks(L);
  fs::remove(L.path);
  if (!quick) {
    std::printf("3. beside 100 robot processes (hub discovery, 50x, 40 s)\n");
    Beside(false);
    Beside(true);
  }
  return 0;
}
