#include "idl/rejections.h"

#include <spdlog/spdlog.h>

namespace flotilla::bus {

void Rejections::Count(const char* topic, const char* why) {
  std::string key = std::string(topic) + ": " + why;
  uint64_t n = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    n = ++counts_[key];
    ++total_;
  }
  if (n == 1 || n % 1000 == 0) {
    spdlog::warn("{}refused a sample ({}){}", who_.empty() ? "" : who_ + " ", key,
                 n == 1 ? "" : fmt::format(", {} so far", n));
  }
}

uint64_t Rejections::total() const {
  std::lock_guard<std::mutex> lock(mu_);
  return total_;
}

std::map<std::string, uint64_t> Rejections::counts() const {
  std::lock_guard<std::mutex> lock(mu_);
  return counts_;
}

}  // namespace flotilla::bus
