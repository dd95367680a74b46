// Tables for Python: named 1-D numpy columns of one length, in order, which
// python/flotilla/_tables.py turns into a numpy structured array (and a
// pandas DataFrame when asked).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <vector>

#include "world/history.h"

namespace flotilla::python {

template <typename T>
pybind11::array_t<T> Array(const std::vector<T>& v) {
  pybind11::array_t<T> a(static_cast<pybind11::ssize_t>(v.size()));
  if (!v.empty()) std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// 0/1 bytes as a numpy bool column.
inline pybind11::array_t<bool> Bools(const std::vector<uint8_t>& v) {
  pybind11::array_t<bool> a(static_cast<pybind11::ssize_t>(v.size()));
  bool* out = a.mutable_data();
  for (size_t i = 0; i < v.size(); ++i) out[i] = v[i] != 0;
  return a;
}

// A run's history (world/history.h) as four tables: "applications" (one row
// a rule application: both halves, labels before and after, times; -1 and
// NaN where a half never came), "losses", "resets" and "deaths".
pybind11::dict HistoryColumns(const world::History& h);

}  // namespace flotilla::python
