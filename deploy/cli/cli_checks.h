// What the command lines say of a bad value or a mistyped flag: a bound in
// words ("must be ≥ 0, got -5"), never CLI11's "not in range 0.000000 to
// 1797…", and the closest flag to one that does not exist.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

namespace flotilla::deploy {

// A number as the command lines write it in help and errors (0.5, 60, 1e+06).
std::string HelpNumber(double v);

// Number validators that say their bound plainly.
CLI::Validator AtLeast(double lo);             // must be ≥ lo
CLI::Validator Above(double lo);               // must be > lo
CLI::Validator Within(double lo, double hi);   // must be from lo to hi

// For an "arguments were not expected" error of `app`'s parse: the first
// unknown --flag with a known flag of the subcommand it was given to that
// is one or two edits away ("--modles: did you mean --modules?").
std::optional<std::string> SuggestFlag(const CLI::App& app, const std::string& error);

}  // namespace flotilla::deploy
