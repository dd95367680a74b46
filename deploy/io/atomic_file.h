// Writing a file whole or not at all: the text goes to a temporary file in
// the same folder, which is renamed over the destination once complete.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

#include "synth/status.h"

namespace flotilla::deploy {

// kOwnerOnly: readable and writable by its owner alone (0600), before a
// byte of it is written (a key).
enum class FileAccess { kShared, kOwnerOnly };
Status WriteFileAtomically(const std::string& path, const std::string& contents,
                           FileAccess access = FileAccess::kShared);

// The same for a file that arrives in pieces (one too large to hold): it is
// there once Commit() succeeds; a writer dropped or failed before leaves
// nothing behind, not even its temporary file.
class AtomicFileWriter {
 public:
  static StatusOr<AtomicFileWriter> Open(const std::string& path, FileAccess access = FileAccess::kShared);
  AtomicFileWriter(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter& operator=(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();

  Status Append(std::string_view bytes);
  Status Commit();  // flushed, closed and renamed over the destination
  const std::string& path() const { return path_; }
  uint64_t size() const { return size_; }

 private:
  AtomicFileWriter(std::string path, std::string tmp, std::FILE* f)
      : path_(std::move(path)), tmp_(std::move(tmp)), f_(f) {}
  Status Fail(const std::string& what, int err);  // drops the temporary file
  void Discard();

  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  uint64_t size_ = 0;
};

}  // namespace flotilla::deploy
