// The Python module flotilla._flotilla: the C++ libraries the command line
// runs, bound for python/flotilla/__init__.py, which is what users import.
#include <pybind11/pybind11.h>

#include "python/bindings.h"

PYBIND11_MODULE(_flotilla, m) {
  m.doc() = "flotilla's C++ libraries (import flotilla, not this)";
  pybind11::register_exception<flotilla::python::Error>(m, "Error", PyExc_ValueError);
  flotilla::python::BindSynth(m);
  flotilla::python::BindSim(m);
  flotilla::python::BindRuns(m);
}
