// What the process-swarm tests share: starting `flotilla run` (in the
// foreground or as a child), reading a run folder, checking that every
// process it started is gone, and keeping a failed test's folder.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "deploy/launch/process_group.h"

namespace flotilla::swarm_testing {

namespace fs = std::filesystem;

inline const std::string kBin = FLOTILLA_BIN;
inline const std::string kSrc = FLOTILLA_SOURCE_DIR;
// Test scenarios run faster than the demo, with timeouts long in simulated time.
inline const std::vector<std::string> kFast = {"--rtf", "1000", "--retry", "5", "--latch-timeout", "300"};

inline fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("flotilla-swarm-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

struct Outcome {
  int code = -1;
  std::string output;
};

inline Outcome Shell(const std::string& cmd) {
  Outcome o;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return o;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) o.output.append(buf, n);
  const int status = pclose(p);
  o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

inline std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += " '" + x + "'";
  return s;
}

inline Outcome Run(const std::string& scenario, const fs::path& out, int domain, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = kFast;
  args.insert(args.end(), extra.begin(), extra.end());
  return Shell(kBin + " run " + kSrc + "/" + scenario + " --out " + out.string() + " --domain " +
               std::to_string(domain) + Join(args));
}

inline nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

inline std::map<std::string, pid_t> Pids(const fs::path& dir) {
  std::map<std::string, pid_t> m;
  std::ifstream in(dir / "processes.txt");
  for (std::string line; std::getline(in, line);) {  // name pid [host]
    std::istringstream fields(line);
    std::string name;
    pid_t pid = 0;
    if (fields >> name >> pid) m[name] = pid;
  }
  return m;
}

// A child of `parent` whose command line holds `args` in a row; 0: none.
inline pid_t ChildWithArgs(pid_t parent, const std::vector<std::string>& args) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(e.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    const size_t close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 1));
    std::string state;
    pid_t ppid = 0;
    if (!(rest >> state >> ppid) || ppid != parent) continue;
    std::ifstream cmd(e.path() / "cmdline");
    std::vector<std::string> argv;
    for (std::string a; std::getline(cmd, a, '\0');) argv.push_back(a);
    if (std::search(argv.begin(), argv.end(), args.begin(), args.end()) != argv.end()) return std::stoi(name);
  }
  return 0;
}

// Every process the run started is gone (reaped by the launcher).
inline void ExpectNoneLeft(const fs::path& dir) {
  const auto pids = Pids(dir);
  EXPECT_FALSE(pids.empty());
  for (const auto& [name, pid] : pids) EXPECT_NE(kill(pid, 0), 0) << name << " (pid " << pid << ") is still there";
}

// Starts `flotilla run` on the demo chain in the background, into `dir`.
inline bool Launch(deploy::ProcessGroup& g, const fs::path& dir, int domain, const std::vector<std::string>& extra = {}) {
  fs::create_directories(dir);
  std::vector<std::string> argv = {kBin, "run", kSrc + "/deploy/scenarios/swarm_chain.textproto", "--out", dir.string(),
                                   "--domain", std::to_string(domain)};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return g.Spawn("flotilla run", argv, (dir / "launcher.log").string()).ok();
}

inline std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream t;
  t << in.rdbuf();
  return t.str();
}

// Waits (60 s at most) until the run's world has started its clock.
inline bool WaitForClock(const fs::path& dir) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if (ReadText(dir / "world.log").find("clock starts") != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

// A passed test's run folder goes; a failed one's stays, with its logs shown.
inline void Done(const fs::path& dir) {
  if (!::testing::Test::HasFailure()) {
    fs::remove_all(dir);
    return;
  }
  for (const char* name : {"launcher.log", "world.log", "agent-0.log"}) {
    std::printf("--- %s\n%s", (dir / name).c_str(), ReadText(dir / name).c_str());
  }
  // CI keeps no run folder: every other agent's warnings and errors, so
  // that a failure seen once can be read from the test's output.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("agent-", 0) != 0 || e.path().extension() != ".log" || name == "agent-0.log") continue;
    std::istringstream in(ReadText(e.path()));
    for (std::string line; std::getline(in, line);) {
      if (line.find("[warning]") != std::string::npos || line.find("[error]") != std::string::npos) {
        std::printf("%s: %s\n", name.c_str(), line.c_str());
      }
    }
  }
  std::printf("run folder kept: %s\n", dir.c_str());
}

}  // namespace flotilla::swarm_testing
