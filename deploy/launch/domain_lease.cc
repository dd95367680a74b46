#include "deploy/launch/domain_lease.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <utility>

namespace flotilla::deploy {

int DiscoveryPort(uint32_t domain) { return 7400 + 250 * static_cast<int>(domain); }

namespace {

// Whether a UDP port can be bound as Cyclone binds its multicast ports
// (shared, SO_REUSEADDR); errno's text if not.
std::string BindProblem(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return std::string("cannot open a UDP socket: ") + std::strerror(errno);
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<uint16_t>(port));
  sa.sin_addr.s_addr = htonl(INADDR_ANY);
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0;
  const int err = errno;
  close(fd);
  return ok ? std::string() : std::strerror(err);
}

}  // namespace

Status CheckDiscoveryPort(uint32_t domain) {
  // The discovery port and the data port beside it (DDSI's d0 and d2).
  const int port = DiscoveryPort(domain);
  for (const auto& [p, what] : {std::pair{port, "discovery"}, {port + 1, "data"}}) {
    const std::string why = BindProblem(p);
    if (why.empty()) continue;
    return Status::Unavailable("DDS domain " + std::to_string(domain) + "'s " + what + " port, UDP " +
                               std::to_string(p) + ", is taken by another program (" + why +
                               "): give this run another --domain, or free the port");
  }
  return Status::Ok();
}

StatusOr<DomainLease> DomainLease::Acquire() {
  const char* tmp = std::getenv("TMPDIR");
  const std::filesystem::path dir = std::filesystem::path(tmp && *tmp ? tmp : "/tmp") / "flotilla-domains";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::Unavailable("cannot create " + dir.string() + ": " + ec.message());
  for (uint32_t id = kFirst; id <= kLast; ++id) {
    const std::string path = (dir / (std::to_string(id) + ".lock")).string();
    const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
      if (CheckDiscoveryPort(id).ok()) return DomainLease(id, fd);
    }
    close(fd);
  }
  return Status::Unavailable("every DDS domain id in " + std::to_string(kFirst) + ".." + std::to_string(kLast) +
                             " is taken by a running flotilla run or its port by another program (give one with "
                             "--domain)");
}

DomainLease::~DomainLease() {
  if (fd_ >= 0) close(fd_);
}

}  // namespace flotilla::deploy
