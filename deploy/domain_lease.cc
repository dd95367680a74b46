#include "deploy/domain_lease.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace flotilla::deploy {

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
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) return DomainLease(id, fd);
    close(fd);
  }
  return Status::Unavailable("every DDS domain id in " + std::to_string(kFirst) + ".." + std::to_string(kLast) +
                             " is taken by a running flotilla run (give one with --domain)");
}

DomainLease::~DomainLease() {
  if (fd_ >= 0) close(fd_);
}

}  // namespace flotilla::deploy
