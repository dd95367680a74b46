// Writing a file whole or not at all: the text goes to a temporary file in
// the same folder, which is renamed over the destination once complete.
#pragma once

#include <string>

#include "synth/status.h"

namespace flotilla::deploy {

// kOwnerOnly: readable and writable by its owner alone (0600), before a
// byte of it is written (a key).
enum class FileAccess { kShared, kOwnerOnly };
Status WriteFileAtomically(const std::string& path, const std::string& contents,
                           FileAccess access = FileAccess::kShared);

}  // namespace flotilla::deploy
