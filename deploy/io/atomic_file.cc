#include "deploy/io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace flotilla::deploy {

StatusOr<AtomicFileWriter> AtomicFileWriter::Open(const std::string& path, FileAccess access) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  // The mode is set as it is made: a key is never readable by others.
  const int fd =
      ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, access == FileAccess::kOwnerOnly ? 0600 : 0666);
  if (fd < 0) return Status::NotFound(path + ": cannot write (" + std::strerror(errno) + ")");
  if (access == FileAccess::kOwnerOnly && ::fchmod(fd, S_IRUSR | S_IWUSR) != 0) {  // an existing tmp of this pid
    const std::string why = std::strerror(errno);
    ::close(fd);
    ::unlink(tmp.c_str());
    return Status::NotFound(path + ": cannot make it private (" + why + ")");
  }
  std::FILE* f = ::fdopen(fd, "wb");
  if (!f) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    ::unlink(tmp.c_str());
    return Status::NotFound(path + ": cannot write (" + why + ")");
  }
  return AtomicFileWriter(path, tmp, f);
}

AtomicFileWriter::AtomicFileWriter(AtomicFileWriter&& other) noexcept
    : path_(std::move(other.path_)),
      tmp_(std::move(other.tmp_)),
      f_(std::exchange(other.f_, nullptr)),
      size_(other.size_) {}

AtomicFileWriter& AtomicFileWriter::operator=(AtomicFileWriter&& other) noexcept {
  if (this != &other) {
    Discard();
    path_ = std::move(other.path_);
    tmp_ = std::move(other.tmp_);
    f_ = std::exchange(other.f_, nullptr);
    size_ = other.size_;
  }
  return *this;
}

AtomicFileWriter::~AtomicFileWriter() { Discard(); }

void AtomicFileWriter::Discard() {
  if (!f_) return;
  std::fclose(f_);
  f_ = nullptr;
  ::unlink(tmp_.c_str());
}

Status AtomicFileWriter::Fail(const std::string& what, int err) {
  Discard();
  return Status::DataLoss(path_ + ": " + what + " (" + (err ? std::strerror(err) : "an I/O error") + ")");
}

Status AtomicFileWriter::Append(std::string_view bytes) {
  if (!f_) return Status::FailedPrecondition(path_ + ": written to after it ended");
  errno = 0;
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f_) != bytes.size())
    return Fail("write failed", errno);
  size_ += bytes.size();
  return Status::Ok();
}

Status AtomicFileWriter::Commit() {
  if (!f_) return Status::FailedPrecondition(path_ + ": committed after it ended");
  errno = 0;
  if (std::fflush(f_) != 0) return Fail("write failed", errno);
  std::FILE* f = std::exchange(f_, nullptr);
  if (std::fclose(f) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    return Status::DataLoss(path_ + ": write failed (" + std::strerror(err) + ")");
  }
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp_.c_str());
    return Status::NotFound(path_ + ": cannot write (" + why + ")");
  }
  return Status::Ok();
}

Status WriteFileAtomically(const std::string& path, const std::string& contents, FileAccess access) {
  auto w = AtomicFileWriter::Open(path, access);
  if (!w.ok()) return w.status();
  if (Status st = w->Append(contents); !st.ok()) return st;
  return w->Commit();
}

}  // namespace flotilla::deploy
