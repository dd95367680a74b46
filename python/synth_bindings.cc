// Targets and synthesis for Python: flotilla.Target and flotilla.Ruleset
// over deploy/io/target_io.h, synth/synthesis.h and deploy/report/synth_report.h,
// the same code `flotilla synth` runs, so that the two say the same.
#include "python/bindings.h"

#include <google/protobuf/text_format.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>

#include "deploy/io/atomic_file.h"
#include "deploy/io/ruleset_io.h"
#include "deploy/report/synth_report.h"
#include "deploy/io/target_io.h"
#include "synth/analysis.h"
#include "synth/invariants.h"
#include "synth/rule.h"

namespace flotilla::python {
namespace {

namespace py = pybind11;

std::string TargetText(const synth::Target& t) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(deploy::TargetToProto(t), &text);
  return text;
}

// The four lattice neighbours of a square-lattice cell: bonds=None bonds
// every pair of adjacent cells.
std::vector<synth::BondSpec> AdjacentBonds(const std::vector<std::pair<int, int>>& cells) {
  std::vector<synth::BondSpec> bonds;
  for (size_t i = 0; i < cells.size(); ++i) {
    for (size_t j = i + 1; j < cells.size(); ++j) {
      const int dx = std::abs(cells[i].first - cells[j].first), dy = std::abs(cells[i].second - cells[j].second);
      if (dx + dy == 1) bonds.push_back({static_cast<int>(i), static_cast<int>(j), 0, 0});
    }
  }
  return bonds;
}

synth::Target TargetFromCells(const std::vector<std::pair<int, int>>& cells,
                              const std::optional<std::vector<std::pair<int, int>>>& bonds, int connectors,
                              const std::string& name) {
  synth::TargetSpec spec;
  spec.name = name;
  spec.connectors = connectors;
  for (const auto& c : cells) spec.cells.push_back(c);
  if (bonds) {
    for (const auto& [a, b] : *bonds) spec.bonds.push_back({a, b, 0, 0});
  } else if (connectors == 4) {
    spec.bonds = AdjacentBonds(cells);
  } else {
    throw Error("bonds=None derives bonds from adjacent cells on the square lattice (connectors=4) only: give the "
                "bonds");
  }
  return Take(synth::Target::Build(spec));
}

std::string RuleKindName(synth::RuleKind k) {
  switch (k) {
    case synth::RuleKind::kLink: return "link";
    case synth::RuleKind::kUpdate: return "update";
    case synth::RuleKind::kUnlink: return "unlink";
  }
  return "?";
}

py::list Rules(const Ruleset& r) {
  py::list out;
  const int n = r.ruleset.connectors();
  for (const synth::Rule& rule : r.ruleset.rules()) {
    auto label = [](synth::RelLabel l) { return py::make_tuple(l.a, l.h); };
    py::dict d;
    d["kind"] = RuleKindName(rule.kind);
    d["reverse"] = rule.reverse;
    d["lhs"] = py::make_tuple(label(rule.lhs[0]), label(rule.lhs[1]));
    d["rhs"] = py::make_tuple(label(rule.rhs[0]), label(rule.rhs[1]));
    d["p"] = rule.p ? py::object(py::float_(*rule.p)) : py::object(py::none());
    d["text"] = synth::ToString(rule, n);
    out.append(std::move(d));
  }
  return out;
}

Ruleset Synthesize(const synth::Target& t, const std::string& algo, int smax, int root, const std::vector<int>& flip) {
  const auto a = synth::ParseAlgorithm(algo);
  if (!a) throw Error("unknown algorithm \"" + algo + "\" (singleton, linchpin, gs or rgs)");
  synth::SynthOptions o;
  o.algorithm = *a;
  o.smax = smax;
  o.root = root;
  o.flip = flip;
  Ruleset r;
  r.target = t;
  r.synthesis = Take(synth::Synthesize(t, o));
  r.ruleset = r.synthesis->ruleset;
  r.algorithm = algo;
  r.smax = smax;
  // As the command line names it (deploy/io/scenario_io.cc).
  r.name = algo;
  if (*a == synth::Algorithm::kRgs || *a == synth::Algorithm::kGs) r.name += " S_max " + std::to_string(smax);
  return r;
}

Ruleset LoadRuleset(const std::string& path) {
  deploy::RulesetFile f = Take(deploy::LoadRuleset(path));
  Ruleset r;
  r.target = f.target;
  r.ruleset = f.ruleset;
  r.algorithm = f.algorithm.empty() ? "file" : f.algorithm;
  r.smax = f.smax;
  r.name = f.name.empty() ? std::filesystem::path(path).stem().string() : f.name;
  return r;
}

// What `flotilla synth --format json` prints of the ruleset (the verification
// added when asked).
deploy::SynthReport Report(const Ruleset& r, int modules) {
  deploy::SynthReport report;
  report.target = &r.target;
  report.algorithm = r.algorithm;
  report.smax = r.smax;
  report.modules = modules;
  report.ruleset = &r.ruleset;
  if (r.synthesis) {
    report.analysis = synth::Analyze(*r.synthesis, r.target);
    report.final_labels = r.synthesis->final_labels;
    report.plan = r.synthesis->plan;
  }
  return report;
}

std::string AnalysisJson(const Ruleset& r, int modules) { return deploy::Json(Report(r, modules)).dump(); }

std::string PaperText(const Ruleset& r, int modules) { return deploy::PaperText(Report(r, modules)); }

// The synthesis invariants (flotilla synth --check): synthesized again with
// its trace, a pure function of the same inputs.
std::vector<std::string> CheckInvariants(const Ruleset& r) {
  if (!r.synthesis) throw Error("check() needs a synthesis (flotilla.synthesize); use verify() on a ruleset file");
  synth::SynthOptions o = r.synthesis->options;
  o.record_trace = true;
  synth::Synthesis traced;
  {
    py::gil_scoped_release nogil;
    traced = Take(synth::Synthesize(r.target, o));
  }
  return synth::CheckInvariants(r.target, traced);
}

std::string VerifyJson(const Ruleset& r, std::optional<int> modules, size_t max_states, bool async,
                       const std::string& protocol) {
  if (protocol != "plain" && protocol != "locked") throw Error("unknown protocol \"" + protocol + "\" (plain or locked)");
  if (protocol == "locked" && !async) throw Error("protocol=\"locked\" goes with async=True (instant updates never wait)");
  if (modules && *modules < 1) throw Error("modules must be >= 1");
  synth::VerifyOptions vo;
  vo.modules = modules.value_or(2 * r.target.size());
  vo.max_states = max_states;
  vo.async = async;
  vo.locked = protocol == "locked";
  deploy::SynthReport report = Report(r, vo.modules);
  {
    py::gil_scoped_release nogil;
    const auto start = std::chrono::steady_clock::now();
    report.verify = Take(synth::Verify(r.ruleset, r.target, vo));
    report.verify_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return deploy::Json(report)["verify"].dump();
}

void SaveRuleset(const Ruleset& r, const std::string& path) {
  synth::Synthesis bare;
  bare.ruleset = r.ruleset;
  const synth::Synthesis* s = r.synthesis ? &*r.synthesis : &bare;
  pb::Ruleset msg = deploy::RulesetToProto(*s, r.target, /*canonical=*/r.synthesis.has_value());
  if (!r.synthesis) {
    msg.set_algorithm(r.algorithm);
    msg.set_smax(static_cast<uint32_t>(r.smax));
  }
  std::string text;
  google::protobuf::TextFormat::PrintToString(msg, &text);
  Check(deploy::WriteFileAtomically(path, text));
}

}  // namespace

void BindSynth(py::module_& m) {
  py::class_<synth::Target>(m, "Target")
      .def_static("load", [](const std::filesystem::path& path) { return Take(deploy::LoadTarget(path.string())); },
                  py::arg("path"))
      .def_static("from_cells", &TargetFromCells, py::arg("cells"), py::arg("bonds") = py::none(),
                  py::arg("connectors") = 4, py::arg("name") = "target")
      .def_property_readonly("name", &synth::Target::name)
      .def_property_readonly("size", &synth::Target::size)
      .def_property_readonly("connectors", &synth::Target::connectors)
      .def_property_readonly("edges",
                             [](const synth::Target& t) {
                               py::list out;
                               for (const synth::Edge& e : t.edges()) out.append(py::make_tuple(e.a, e.b, e.slot_a, e.slot_b));
                               return out;
                             })
      .def_property_readonly("cells",
                             [](const synth::Target& t) {
                               py::list out;
                               for (const synth::Point& p : t.cells()) out.append(py::make_tuple(p.x, p.y));
                               return out;
                             })
      .def("text", &TargetText)
      .def("save", [](const synth::Target& t, const std::filesystem::path& path) {
        Check(deploy::WriteFileAtomically(path.string(), TargetText(t)));
      }, py::arg("path"));

  py::class_<Ruleset>(m, "Ruleset")
      .def_static("load", &LoadRuleset, py::arg("path"))
      .def_readonly("target", &Ruleset::target)
      .def_readonly("name", &Ruleset::name)
      .def_readonly("algorithm", &Ruleset::algorithm)
      .def_readonly("smax", &Ruleset::smax)
      .def_property_readonly("connectors", [](const Ruleset& r) { return r.ruleset.connectors(); })
      .def_property_readonly("synthesized", [](const Ruleset& r) { return r.synthesis.has_value(); })
      .def("rules", &Rules)
      .def("_analysis_json", &AnalysisJson, py::arg("modules"))
      .def("_paper_text", &PaperText, py::arg("modules"))
      .def("check", &CheckInvariants)
      .def("_verify_json", &VerifyJson, py::arg("modules"), py::arg("max_states"), py::arg("async_"), py::arg("protocol"))
      .def("save", &SaveRuleset, py::arg("path"));

  m.def("synthesize", &Synthesize, py::arg("target"), py::arg("algo") = "rgs", py::arg("smax") = 2,
        py::arg("root") = 0, py::arg("flip") = std::vector<int>{});
}

}  // namespace flotilla::python
