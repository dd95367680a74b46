// Running the `flotilla` binary as a user would, for the command-line tests.
#pragma once

#include <stdlib.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace flotilla::testing {

struct Result {
  int code;
  std::string out, err;
};

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string Source(const std::string& rel) { return std::string(FLOTILLA_SOURCE_DIR) + "/" + rel; }

// The chain of six, the target most command-line tests synthesize for.
inline const std::string kChain = Source("deploy/targets/chain6.textproto");

inline std::string TempDir() {
  static std::string dir = [] {
    char tmpl[] = "/tmp/flotilla-cli-XXXXXX";
    return std::string(mkdtemp(tmpl));
  }();
  return dir;
}

inline Result Flotilla(const std::string& args) {
  const std::string out = TempDir() + "/out", err = TempDir() + "/err";
  const std::string cmd = std::string(FLOTILLA_BIN) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
}

inline std::string Write(const std::string& name, const std::string& text) {
  const std::string path = TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace flotilla::testing
