// What the Python module's bindings share: the ruleset as Python holds it,
// and failed Status values as the Python exception flotilla.Error, with the
// command line's messages (file:line:col for bad files).
#pragma once

#include <pybind11/pybind11.h>

#include <optional>
#include <stdexcept>
#include <string>

#include "synth/ruleset.h"
#include "synth/status.h"
#include "synth/synthesis.h"
#include "synth/target.h"

namespace flotilla::python {

// Raised to Python as flotilla.Error (a ValueError).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline void Check(const Status& s) {
  if (!s.ok()) throw Error(s.message());
}

template <typename T>
T Take(StatusOr<T> s) {
  if (!s.ok()) throw Error(s.status().message());
  return std::move(s).value();
}

// A ruleset with the target it builds: synthesized here (with what the
// synthesis knows) or loaded from a file.
struct Ruleset {
  synth::Target target;
  synth::Ruleset ruleset;
  std::optional<synth::Synthesis> synthesis;
  std::string name;       // as the command line names it: "rgs S_max 2", "linchpin", a file's name
  std::string algorithm;  // "rgs", ... or "file"
  int smax = 0;
};

void BindSynth(pybind11::module_& m);
void BindSim(pybind11::module_& m);
void BindRuns(pybind11::module_& m);

}  // namespace flotilla::python
