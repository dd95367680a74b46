// What the fuzz targets share: a place on disk for loaders that take a path
// (one folder per process, removed at exit), and the shipped files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace flotilla::fuzz {

// This process's scratch folder (created on first use).
const std::string& ScratchDir();

// Writes the input to ScratchDir()/`name` (replacing it) and returns its path.
std::string WriteInput(const uint8_t* data, size_t size, const std::string& name);

// A file of the source tree, e.g. "deploy/targets/chain6.textproto".
std::string SourcePath(std::string_view relative);

inline std::string AsString(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace flotilla::fuzz

// A property every accepted input must keep; a broken one is a finding.
#define FUZZ_ASSERT(cond)                                                               \
  do {                                                                                  \
    if (!(cond)) ::flotilla::fuzz::Fail(__FILE__, __LINE__, #cond);                     \
  } while (0)

namespace flotilla::fuzz {
[[noreturn]] void Fail(const char* file, int line, const char* what);
}  // namespace flotilla::fuzz
