// Writing a file whole or not at all: the text goes to a temporary file in
// the same folder, which is renamed over the destination once complete.
#pragma once

#include <string>

#include "synth/status.h"

namespace flotilla::deploy {

Status WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace flotilla::deploy
