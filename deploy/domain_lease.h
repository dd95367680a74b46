// A DDS domain id held for the life of a run, so that concurrent runs on one
// host never share a domain: an exclusive flock on
// $TMPDIR/flotilla-domains/<id>.lock, released when the process exits, even
// by SIGKILL. Tests name their own ids (tests/README.md), outside this range.
#pragma once

#include <cstdint>
#include <utility>

#include "synth/status.h"

namespace flotilla::deploy {

class DomainLease {
 public:
  static constexpr uint32_t kFirst = 100, kLast = 199;
  // The first free id of [kFirst, kLast].
  static StatusOr<DomainLease> Acquire();

  DomainLease(DomainLease&& o) noexcept : id_(o.id_), fd_(std::exchange(o.fd_, -1)) {}
  DomainLease& operator=(DomainLease&&) = delete;
  DomainLease(const DomainLease&) = delete;
  ~DomainLease();
  uint32_t id() const { return id_; }

 private:
  DomainLease(uint32_t id, int fd) : id_(id), fd_(fd) {}
  uint32_t id_;
  int fd_;
};

}  // namespace flotilla::deploy
