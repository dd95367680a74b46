#include "tests/fuzz/fuzz_files.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace flotilla::fuzz {
namespace {

// Removed when the process ends normally (a crash leaves it for the
// artifact's reader; it is under the system's temporary folder).
struct Scratch {
  std::filesystem::path dir;
  Scratch() {
    dir = std::filesystem::temp_directory_path() / ("flotilla-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace

const std::string& ScratchDir() {
  static const Scratch scratch;
  static const std::string path = scratch.dir.string();
  return path;
}

std::string WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(ScratchDir()) / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) Fail(__FILE__, __LINE__, "cannot write the input to the scratch folder");
  return p.string();
}

std::string SourcePath(std::string_view relative) {
  return std::string(FLOTILLA_SOURCE_DIR) + "/" + std::string(relative);
}

void Fail(const char* file, int line, const char* what) {
  std::fprintf(stderr, "%s:%d: property broken: %s\n", file, line, what);
  std::abort();
}

}  // namespace flotilla::fuzz
