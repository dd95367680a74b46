// Where flotilla's programs are: flotilla, flotilla-world, flotilla-agent
// and flotilla-monitor sit side by side (with cyclonedds.xml), so each
// finds the others next to itself.
#pragma once

#include <filesystem>

namespace flotilla::deploy {

std::filesystem::path ProgramDir();

}  // namespace flotilla::deploy
