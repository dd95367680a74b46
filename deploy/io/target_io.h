// Targets as written in files (idl/flotilla.proto Target) and as synth sees
// them, in both directions.
#pragma once

#include <string>

#include "deploy/io/textproto.h"
#include "flotilla.pb.h"
#include "synth/target.h"

namespace flotilla::deploy {

// Validates and converts; errors carry "file:line:col" from `where`.
StatusOr<synth::Target> TargetFromProto(const pb::Target& msg, const SourceMap& where);

// Loads a target file.
StatusOr<synth::Target> LoadTarget(const std::string& path);

// The target as a message; cells are written where the lattice has them.
pb::Target TargetToProto(const synth::Target& t);

}  // namespace flotilla::deploy
