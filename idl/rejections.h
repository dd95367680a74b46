// Samples a process refused, counted by topic and reason ("link: wrong
// sender"), for its report. The first of each kind is logged as a warning,
// then every 1000th, so that a flood does not become a flood of logs.
// Thread-safe: a process counts from its receive thread and its main one.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace flotilla::bus {

class Rejections {
 public:
  explicit Rejections(std::string who = "") : who_(std::move(who)) {}
  void Count(const char* topic, const char* why);
  uint64_t total() const;
  // "topic: why" -> count.
  std::map<std::string, uint64_t> counts() const;

 private:
  const std::string who_;
  mutable std::mutex mu_;
  std::map<std::string, uint64_t> counts_;
  uint64_t total_ = 0;
};

}  // namespace flotilla::bus
