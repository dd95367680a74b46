// The version `flotilla --version` prints; a host's supervisor must print
// the launcher's (deploy/launch/remote_host.h), since the plan and the bus's
// types are only guaranteed between equal versions.
#pragma once

namespace flotilla::deploy {

inline constexpr char kFlotillaVersion[] = "flotilla 0.1.0";

}  // namespace flotilla::deploy
