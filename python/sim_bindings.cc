// Simulation for Python: flotilla.simulate over deploy/io/scenario_io.h (the
// setup resolved, defaulted and checked as `flotilla sim` resolves its
// flags) and deploy/report/sim_ensemble.h (the runs, at the microscopic or the
// agent level, well-mixed or in the tank), with per-run numpy arrays and
// the summary `flotilla sim --format json` prints. The GIL is released while
// the runs go; Ctrl-C stops them.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <map>

#include "deploy/io/scenario_io.h"
#include "deploy/report/sim_ensemble.h"
#include "deploy/report/sim_json.h"
#include "python/bindings.h"
#include "python/columns.h"

namespace flotilla::python {
namespace {

namespace py = pybind11;

// Python's keyword arguments (those not None), as `flotilla sim`'s flags.
struct SimRequest {
  deploy::SimOverrides overrides;
  std::optional<int> stop_at_yield;
  bool history = false;
};

SimRequest ReadOptions(const py::dict& options) {
  SimRequest q;
  deploy::SimOverrides& o = q.overrides;
  using Setter = std::function<void(const py::handle&)>;
  const std::map<std::string, Setter> setters = {
      {"modules", [&](const py::handle& v) { o.modules = v.cast<int>(); }},
      {"runs", [&](const py::handle& v) { o.runs = v.cast<int>(); }},
      {"steps", [&](const py::handle& v) { o.steps = v.cast<uint64_t>(); }},
      {"mode", [&](const py::handle& v) { o.mode = v.cast<std::string>(); }},
      {"sampler", [&](const py::handle& v) { o.sampler = v.cast<std::string>(); }},
      {"p_rev", [&](const py::handle& v) { o.p_rev = v.cast<double>(); }},
      {"seed", [&](const py::handle& v) { o.seed = v.cast<uint64_t>(); }},
      {"threads", [&](const py::handle& v) { o.threads = v.cast<int>(); }},
      {"sample_every", [&](const py::handle& v) { o.sample_every = v.cast<uint64_t>(); }},
      {"reverse_p_rev", [&](const py::handle& v) { o.reverse_p_rev = v.cast<bool>(); }},
      {"stop_at_yield", [&](const py::handle& v) { q.stop_at_yield = v.cast<int>(); }},
      {"level", [&](const py::handle& v) { o.level = v.cast<std::string>(); }},
      {"world", [&](const py::handle& v) { o.world = v.cast<std::string>(); }},
      {"duration", [&](const py::handle& v) { o.duration_s = v.cast<double>(); }},
      {"flow", [&](const py::handle& v) { o.flow_path = py::str(v).cast<std::string>(); }},
      {"encounter_rate", [&](const py::handle& v) { o.encounter_rate_hz = v.cast<double>(); }},
      // A number of seconds, or the command line's spec ("uniform:0.1,0.5").
      {"link_delay", [&](const py::handle& v) { o.link_delay = py::str(v).cast<std::string>(); }},
      {"loss", [&](const py::handle& v) { o.loss = v.cast<double>(); }},
      {"duplication", [&](const py::handle& v) { o.duplication = v.cast<double>(); }},
      {"reordering", [&](const py::handle& v) { o.reordering = v.cast<double>(); }},
      {"link_rate", [&](const py::handle& v) { o.link_rate_hz = v.cast<double>(); }},
      {"retry", [&](const py::handle& v) { o.retry_s = v.cast<double>(); }},
      {"latch_timeout", [&](const py::handle& v) { o.latch_timeout_s = v.cast<double>(); }},
      {"unlink_rate", [&](const py::handle& v) { o.unlink_rate_hz = v.cast<double>(); }},
      {"protocol", [&](const py::handle& v) { o.protocol = v.cast<std::string>(); }},
      {"history", [&](const py::handle& v) { q.history = v.cast<bool>(); }},
  };
  for (const auto& [key, value] : options) {
    const std::string k = py::str(key).cast<std::string>();
    auto it = setters.find(k);
    if (it == setters.end()) throw py::type_error("simulate() got an unexpected keyword argument '" + k + "'");
    if (value.is_none()) continue;
    try {
      it->second(value);
    } catch (const py::cast_error&) {
      throw py::type_error("simulate(): " + k + " must be a " +
                           (k == "mode" || k == "sampler" || k == "level" || k == "world" || k == "protocol" ? "str" : "number") +
                           ", not " + py::str(py::type::of(value)).cast<std::string>());
    }
  }
  return q;
}

// The scenario file (if any) under the arguments, as `flotilla sim SCENARIO
// --flags` takes it; a ruleset given stands in for the scenario's.
deploy::SimSetup Resolve(const Ruleset* r, const std::string& scenario, const SimRequest& q) {
  deploy::SimOverrides o = q.overrides;
  if (r) {
    o.target = r->target;
    o.ruleset = deploy::NamedRuleset{r->name, r->ruleset};
  }
  deploy::SimSetup s = Take(deploy::LoadSimSetup(scenario, o));
  if (s.rulesets.size() != 1) {
    std::string names;
    for (const deploy::NamedRuleset& n : s.rulesets) names += (names.empty() ? "" : ", ") + n.name;
    throw Error(scenario + " compares " + std::to_string(s.rulesets.size()) + " rulesets (" + names +
                "): simulate one, given as ruleset=");
  }
  if (q.stop_at_yield) {
    const int most = s.micro.modules / s.target.size();
    if (*q.stop_at_yield < 0 || *q.stop_at_yield > most) {
      throw Error("stop_at_yield " + std::to_string(*q.stop_at_yield) + " is more than " +
                  std::to_string(s.micro.modules) + " modules allow (" + std::to_string(most) + ")");
    }
    s.micro.stop_at_yield = *q.stop_at_yield;
    s.agent.stop_at_yield = *q.stop_at_yield;
  }
  if (q.history && !s.agents) throw Error("history needs the agent level (level=\"agents\")");
  return s;
}

// Runs the ensemble without the GIL. `progress(done, total)` is called from
// this thread about ten times a second, with the GIL; so are Python's signal
// handlers, and a KeyboardInterrupt (or the callback's exception) stops the
// runs and is raised once they have stopped.
deploy::SimEnsemble RunWithoutGil(const deploy::SimSetup& s, bool history, const py::object& progress) {
  std::atomic<bool> stop{false};
  bool raised = false;
  deploy::SimEnsembleOptions o;
  o.stop = &stop;
  o.keep_history = history;
  o.progress = [&](int done, int total) {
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
  };
  StatusOr<deploy::SimEnsemble> e = Status::Internal("not run");
  {
    py::gil_scoped_release nogil;
    e = deploy::RunSimEnsemble(s, s.rulesets.front(), o);
  }
  if (raised) throw py::error_already_set();
  return Take(std::move(e));
}

// The yield of every run at each sample (a run that stopped at its yield
// keeps it: its curve stays flat from there), and for the agent level the
// simulated time of each sample (NaN after a run's end).
void AddCurves(const deploy::SimSetup& s, const deploy::SimEnsemble& e, py::dict& out) {
  const uint64_t every = s.micro.sample_every;
  const size_t samples = static_cast<size_t>(s.micro.steps / every) + 1;
  const size_t runs = e.ensemble.runs.size();
  std::vector<uint64_t> steps(samples);
  for (size_t j = 0; j < samples; ++j) steps[j] = j * every;
  out["steps"] = Array(steps);
  py::array_t<uint16_t> yields({static_cast<py::ssize_t>(runs), static_cast<py::ssize_t>(samples)});
  auto y = yields.mutable_unchecked<2>();
  for (size_t i = 0; i < runs; ++i) {
    const std::vector<uint16_t>& curve = e.ensemble.runs[i].yield;
    const uint16_t last = curve.empty() ? 0 : curve.back();
    for (size_t j = 0; j < samples; ++j) {
      y(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(j)) = j < curve.size() ? curve[j] : last;
    }
  }
  out["yields"] = yields;
  if (!e.agents) return;
  py::array_t<double> times({static_cast<py::ssize_t>(runs), static_cast<py::ssize_t>(samples)});
  auto t = times.mutable_unchecked<2>();
  for (size_t i = 0; i < runs; ++i) {
    const std::vector<double>& at = e.agent_runs[i].result.sample_time_s;
    for (size_t j = 0; j < samples; ++j) {
      t(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(j)) = j < at.size() ? at[j] : std::nan("");
    }
  }
  out["times"] = times;
}

template <typename T, typename F>
py::array_t<T> PerRun(const std::vector<world::RunResult>& runs, F of) {
  std::vector<T> v;
  v.reserve(runs.size());
  for (const world::RunResult& r : runs) v.push_back(static_cast<T>(of(r)));
  return Array(v);
}

template <typename T, typename F>
py::array_t<T> PerAgentRun(const std::vector<deploy::AgentRun>& runs, F of) {
  std::vector<T> v;
  v.reserve(runs.size());
  for (const deploy::AgentRun& r : runs) v.push_back(static_cast<T>(of(r.result)));
  return Array(v);
}

// The agent level's own per-run figures: when (NaN where never), the
// faults, and each run's history if asked.
void AddAgentRuns(const deploy::SimEnsemble& e, bool history, py::dict& out) {
  using R = world::AgentRunResult;
  auto when = [](double t) { return t >= 0 ? t : std::nan(""); };
  const std::vector<deploy::AgentRun>& runs = e.agent_runs;
  std::vector<uint32_t> index;
  for (const deploy::AgentRun& r : runs) index.push_back(r.index);
  out["run_index"] = Array(index);
  out["first_target_time"] = PerAgentRun<double>(runs, [&](const R& x) { return when(x.first_target_time_s); });
  out["max_yield_time"] = PerAgentRun<double>(runs, [&](const R& x) { return when(x.max_yield_time_s); });
  out["end_time"] = PerAgentRun<double>(runs, [](const R& x) { return x.end_time_s; });
  py::dict faults;
  faults["wrong_structures"] = PerAgentRun<uint64_t>(runs, [](const R& x) { return x.faults.wrong_structures; });
  faults["aborted"] = PerAgentRun<uint64_t>(runs, [](const R& x) { return x.faults.aborted; });
  faults["timeout_releases"] = PerAgentRun<uint64_t>(runs, [](const R& x) { return x.faults.timeout_releases; });
  faults["lost_latches"] = PerAgentRun<uint64_t>(runs, [](const R& x) { return x.faults.lost_latches; });
  faults["stale_firings"] = PerAgentRun<uint64_t>(runs, [](const R& x) { return x.faults.stale_firings; });
  faults["bonds_lost"] = PerAgentRun<uint64_t>(runs, [](const R& x) { return x.faults.bonds_lost; });
  faults["label_resets"] = PerAgentRun<uint64_t>(runs, [](const R& x) { return x.faults.label_resets; });
  faults["messages"] = PerAgentRun<uint64_t>(runs, [](const R& x) { return x.faults.messages; });
  faults["numerical_resets"] = PerAgentRun<uint64_t>(runs, [](const R& x) { return x.faults.numerical_resets; });
  out["faults"] = faults;
  if (history) {
    py::list histories;
    for (const deploy::AgentRun& r : runs) {
      py::dict h = HistoryColumns(r.result.history);
      h["run"] = r.index;
      histories.append(h);
    }
    out["histories"] = histories;
  }
}

py::dict Simulate(const Ruleset* r, const std::string& scenario, const py::dict& options,
                  const py::object& progress) {
  const SimRequest q = ReadOptions(options);
  const deploy::SimSetup s = Resolve(r, scenario, q);
  const deploy::SimEnsemble e = RunWithoutGil(s, q.history, progress);

  py::dict out;
  out["level"] = s.agents ? "agents" : "micro";
  out["world"] = s.tank ? "tank" : "well-mixed";
  AddCurves(s, e, out);
  const std::vector<world::RunResult>& runs = e.ensemble.runs;
  using RR = world::RunResult;
  out["first_target_step"] = PerRun<int64_t>(runs, [](const RR& x) { return x.first_target_step; });
  out["max_yield_step"] = PerRun<int64_t>(runs, [](const RR& x) { return x.max_yield_step; });
  out["final_yield"] = PerRun<int32_t>(runs, [](const RR& x) { return x.final_yield; });
  out["links"] = PerRun<uint64_t>(runs, [](const RR& x) { return x.counters.links; });
  out["unlinks"] = PerRun<uint64_t>(runs, [](const RR& x) { return x.counters.unlinks; });
  out["wrong_structures"] = PerRun<uint64_t>(runs, [](const RR& x) { return x.counters.wrong_structures; });
  if (e.agents) AddAgentRuns(e, q.history, out);
  out["max_yield"] = s.micro.modules / s.target.size();
  out["seed"] = s.ensemble.seed;
  nlohmann::json doc = deploy::SimDocumentJson(s, e.ensemble.interrupted);
  doc["rulesets"].push_back(deploy::SimEnsembleJson(e));
  out["summary_json"] = doc.dump();
  return out;
}

}  // namespace

void BindSim(py::module_& m) {
  m.def("_simulate", &Simulate, py::arg("ruleset").none(true), py::arg("scenario"), py::arg("options"),
        py::arg("progress"));
}

}  // namespace flotilla::python
