// The microscopic model for Python: flotilla.simulate over
// deploy/scenario_io.h (the setup resolved, defaulted and checked as
// `flotilla sim` resolves its flags) and world/ensemble.h, with the yield
// curves as numpy arrays and the summary `flotilla sim --format json`
// prints. The GIL is released while the runs go; Ctrl-C stops them.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>

#include "deploy/scenario_io.h"
#include "deploy/sim_json.h"
#include "python/bindings.h"
#include "world/ensemble.h"
#include "world/yield_stats.h"

namespace flotilla::python {
namespace {

namespace py = pybind11;

struct SimKwargs {
  std::optional<int> modules, runs, threads;
  std::optional<uint64_t> steps, sample_every, seed;
  std::optional<std::string> mode;
  std::optional<double> p_rev;
  bool reverse_p_rev = false;
  std::optional<int> stop_at_yield;
};

deploy::SimSetup Resolve(const Ruleset& r, const SimKwargs& k) {
  deploy::SimOverrides o;
  o.target = r.target;
  o.ruleset = deploy::NamedRuleset{r.name, r.ruleset};
  o.modules = k.modules;
  o.runs = k.runs;
  o.threads = k.threads;
  o.steps = k.steps;
  o.sample_every = k.sample_every;
  o.seed = k.seed;
  o.mode = k.mode;
  o.p_rev = k.p_rev;
  o.reverse_p_rev = k.reverse_p_rev;
  deploy::SimSetup s = Take(deploy::LoadSimSetup("", o));
  if (k.stop_at_yield) {
    const int most = s.micro.modules / s.target.size();
    if (*k.stop_at_yield < 0 || *k.stop_at_yield > most) {
      throw Error("stop_at_yield " + std::to_string(*k.stop_at_yield) + " is more than " +
                  std::to_string(s.micro.modules) + " modules allow (" + std::to_string(most) + ")");
    }
    s.micro.stop_at_yield = *k.stop_at_yield;
  }
  return s;
}

// Runs the ensemble without the GIL. `progress(done, total)` is called from
// this thread about ten times a second, with the GIL; so are Python's signal
// handlers, and a KeyboardInterrupt (or the callback's exception) stops the
// runs and is raised once they have stopped.
world::Ensemble RunWithoutGil(const deploy::SimSetup& s, const py::object& progress) {
  std::atomic<bool> stop{false};
  bool raised = false;
  world::Ensemble e;
  {
    py::gil_scoped_release nogil;
    e = world::RunEnsemble(s.rulesets.front().ruleset, s.target, s.micro, s.ensemble, &stop, [&](int done, int total) {
      py::gil_scoped_acquire gil;
      if (raised) return;
      if (PyErr_CheckSignals() != 0) {
        raised = true;
      } else if (!progress.is_none()) {
        try {
          progress(done, total);
        } catch (py::error_already_set& err) {
          err.restore();
          raised = true;
        }
      }
      if (raised) stop = true;
    });
  }
  if (raised) throw py::error_already_set();
  return e;
}

template <typename T>
py::array_t<T> Column(const std::vector<world::RunResult>& runs, T (*of)(const world::RunResult&)) {
  py::array_t<T> a(static_cast<py::ssize_t>(runs.size()));
  auto v = a.template mutable_unchecked<1>();
  for (size_t i = 0; i < runs.size(); ++i) v(static_cast<py::ssize_t>(i)) = of(runs[i]);
  return a;
}

py::dict Simulate(const Ruleset& r, const SimKwargs& k, const py::object& progress) {
  const deploy::SimSetup s = Resolve(r, k);
  const auto start = std::chrono::steady_clock::now();
  const world::Ensemble e = RunWithoutGil(s, progress);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const world::RunResult& run : e.runs) {
    if (!run.status.ok()) Check(run.status.WithPrefix("ruleset " + r.name));
  }

  // Every run samples the yield at steps 0, sample_every, ... (a run that
  // stopped at its yield keeps it: the curve stays flat from there).
  const uint64_t every = s.micro.sample_every;
  const size_t samples = static_cast<size_t>(s.micro.steps / every) + 1;
  py::array_t<uint64_t> steps(static_cast<py::ssize_t>(samples));
  for (size_t j = 0; j < samples; ++j) steps.mutable_at(static_cast<py::ssize_t>(j)) = j * every;
  py::array_t<uint16_t> yields({static_cast<py::ssize_t>(e.runs.size()), static_cast<py::ssize_t>(samples)});
  auto y = yields.mutable_unchecked<2>();
  for (size_t i = 0; i < e.runs.size(); ++i) {
    const std::vector<uint16_t>& curve = e.runs[i].yield;
    for (size_t j = 0; j < samples; ++j) {
      const uint16_t last = curve.empty() ? 0 : curve.back();
      y(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(j)) = j < curve.size() ? curve[j] : last;
    }
  }

  nlohmann::json doc = deploy::SimDocumentJson(s, e.interrupted);
  doc["rulesets"].push_back(deploy::EnsembleJson(r.name, world::Summarize(e, s.micro, s.target.size()), seconds));
  py::dict out;
  out["steps"] = steps;
  out["yields"] = yields;
  out["first_target_step"] = Column<int64_t>(e.runs, [](const world::RunResult& x) { return x.first_target_step; });
  out["max_yield_step"] = Column<int64_t>(e.runs, [](const world::RunResult& x) { return x.max_yield_step; });
  out["final_yield"] = Column<int32_t>(e.runs, [](const world::RunResult& x) { return int32_t{x.final_yield}; });
  out["links"] = Column<uint64_t>(e.runs, [](const world::RunResult& x) { return x.counters.links; });
  out["unlinks"] = Column<uint64_t>(e.runs, [](const world::RunResult& x) { return x.counters.unlinks; });
  out["wrong_structures"] =
      Column<uint64_t>(e.runs, [](const world::RunResult& x) { return x.counters.wrong_structures; });
  out["max_yield"] = s.micro.modules / s.target.size();
  out["seed"] = s.ensemble.seed;
  out["summary_json"] = doc.dump();
  return out;
}

}  // namespace

void BindSim(py::module_& m) {
  m.def(
      "_simulate",
      [](const Ruleset& r, std::optional<int> modules, std::optional<int> runs, std::optional<uint64_t> steps,
         std::optional<std::string> mode, std::optional<double> p_rev, std::optional<uint64_t> seed,
         std::optional<int> threads, std::optional<uint64_t> sample_every, bool reverse_p_rev,
         std::optional<int> stop_at_yield, const py::object& progress) {
        SimKwargs k;
        k.modules = modules;
        k.runs = runs;
        k.steps = steps;
        k.mode = mode;
        k.p_rev = p_rev;
        k.seed = seed;
        k.threads = threads;
        k.sample_every = sample_every;
        k.reverse_p_rev = reverse_p_rev;
        k.stop_at_yield = stop_at_yield;
        return Simulate(r, k, progress);
      },
      py::arg("ruleset"), py::arg("modules"), py::arg("runs"), py::arg("steps"), py::arg("mode"), py::arg("p_rev"),
      py::arg("seed"), py::arg("threads"), py::arg("sample_every"), py::arg("reverse_p_rev"), py::arg("stop_at_yield"),
      py::arg("progress"));
}

}  // namespace flotilla::python
