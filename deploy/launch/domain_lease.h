// A DDS domain id held for the life of a run, so that concurrent runs on one
// host never share a domain: an exclusive flock on
// $TMPDIR/flotilla-domains/<id>.lock, released when the process exits, even
// by SIGKILL. Tests name their own ids (tests/README.md), outside this range.
// The range lies below 102, as ROS 2 advises on Linux: a domain's ports
// (7400 + 250 x id) then lie below the kernel's ephemeral ports (32768 on),
// which any program's socket may take at random.
#pragma once

#include <cstdint>
#include <utility>

#include "synth/status.h"

namespace flotilla::deploy {

// The UDP port of a domain's discovery (DDSI's default port mapping:
// 7400 + 250 x domain), which every participant of the domain binds.
int DiscoveryPort(uint32_t domain);
// Whether this host can still bind it and the data port beside it as
// Cyclone does (shared with other DDS participants, not with a program that
// holds it alone); if not, a message that names the port and the cure.
Status CheckDiscoveryPort(uint32_t domain);

class DomainLease {
 public:
  static constexpr uint32_t kFirst = 60, kLast = 101;
  // The first free id of [kFirst, kLast] whose discovery port is free.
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
