#include "idl/host_clock.h"

#include <time.h>

#include <cctype>
#include <fstream>
#include <string>

namespace flotilla::bus {

int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::pair<uint64_t, uint64_t> BootId() {
  std::ifstream in("/proc/sys/kernel/random/boot_id");
  std::string s, hex;
  if (!std::getline(in, s)) return {0, 0};
  for (char c : s) {
    if (std::isxdigit(static_cast<unsigned char>(c))) hex += c;
  }
  if (hex.size() != 32) return {0, 0};
  return {std::stoull(hex.substr(0, 16), nullptr, 16), std::stoull(hex.substr(16), nullptr, 16)};
}

}  // namespace flotilla::bus
