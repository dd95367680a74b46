#include "deploy/atomic_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace flotilla::deploy {

Status WriteFileAtomically(const std::string& path, const std::string& contents, FileAccess access) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return Status::NotFound(path + ": cannot write (" + std::strerror(errno) + ")");
    if (access == FileAccess::kOwnerOnly && ::chmod(tmp.c_str(), S_IRUSR | S_IWUSR) != 0) {
      const std::string why = std::strerror(errno);
      std::remove(tmp.c_str());
      return Status::NotFound(path + ": cannot make it private (" + why + ")");
    }
    errno = 0;
    out << contents;
    out.flush();
    if (!out) {
      const std::string why = errno ? std::strerror(errno) : "an I/O error";
      std::remove(tmp.c_str());
      return Status::DataLoss(path + ": write failed (" + why + ")");
    }
    out.close();
    if (!out) {
      const std::string why = errno ? std::strerror(errno) : "an I/O error";
      std::remove(tmp.c_str());
      return Status::DataLoss(path + ": write failed (" + why + ")");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return Status::NotFound(path + ": cannot write (" + why + ")");
  }
  return Status::Ok();
}

}  // namespace flotilla::deploy
