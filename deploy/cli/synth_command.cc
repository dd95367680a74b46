#include "deploy/cli/synth_command.h"

#include <google/protobuf/text_format.h>
#include <spdlog/spdlog.h>

#include <chrono>

#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/io/ruleset_io.h"
#include "deploy/report/synth_report.h"
#include "deploy/io/target_io.h"
#include "synth/invariants.h"

namespace flotilla::deploy {

CLI::App* AddSynthCommand(CLI::App& app, SynthArgs& a) {
  CLI::App* cmd = app.add_subcommand("synth", "Synthesize a ruleset for a target and print it with its analysis");
  cmd->add_option("target", a.target_path, "Target file (.textproto), e.g. deploy/targets/chain6.textproto");
  cmd->add_option("--ruleset", a.ruleset_path, "Analyse or verify this ruleset file instead of synthesizing")
      ->excludes("target");
  cmd->add_option("--algo", a.algorithm, "Algorithm")
      ->check(CLI::IsMember({"singleton", "linchpin", "gs", "rgs"}))
      ->capture_default_str();
  cmd->add_option("--smax", a.smax, "S_max: the largest sub-assembly built concurrently (GS, RGS)")
      ->capture_default_str();
  cmd->add_option("--root", a.root, "Root vertex of the GS traversal")->capture_default_str();
  cmd->add_option("--flip", a.flip, "RGS: give the block holding vertex V its other congruence (repeatable)");
  cmd->add_option("-o,--output", a.out_path, "Write the ruleset (text format) to this file");
  cmd->add_option("--format", a.format, "What to print")
      ->check(CLI::IsMember({"paper", "textproto", "json"}))
      ->capture_default_str();
  cmd->add_flag("--check", a.check, "Check invariants I1-I7; exit 1 if one fails");
  cmd->add_flag("--verify", a.verify,
                "Explore every reachable configuration of a small swarm; exit 1 on deadlock, stable wrong "
                "structures or a target that is not absorbing");
  cmd->add_flag("--async", a.verify_async,
                "With --verify: each update is a message in flight along a bond, delivered by a transition of its "
                "own among links and unlinks anywhere; exit 1 also if a shape the instant model never forms is "
                "reachable (the shortest trace to it is printed)");
  cmd->add_option("--protocol", a.protocol,
                  "With --verify --async: plain (default) or locked (a link or unlink only between components "
                  "with no update in flight, as the locked protocol of the robots guarantees)")
      ->check(CLI::IsMember({"plain", "locked"}))
      ->capture_default_str();
  cmd->add_option("--modules", a.modules, "Swarm size: for the maximum yield (default 24) and --verify (default 2|V|)");
  cmd->add_option("--max-states", a.max_states, "--verify stops after this many states")->capture_default_str();
  return cmd;
}

namespace {

// What the command works on: a synthesis of a target, or a ruleset file;
// the report points into it (it does not move).
struct Subject {
  std::optional<synth::Target> target;
  std::optional<synth::Synthesis> synthesis;
  std::optional<RulesetFile> file;
  SynthReport report;
};

Status SynthesizeTarget(const SynthArgs& a, Subject& s) {
  auto t = LoadTarget(a.target_path);
  if (!t.ok()) return t.status();
  s.target = std::move(t).value();
  synth::SynthOptions o;
  o.algorithm = *synth::ParseAlgorithm(a.algorithm);
  o.smax = a.smax;
  o.root = a.root;
  o.flip = a.flip;
  o.record_trace = a.check;
  auto syn = synth::Synthesize(*s.target, o);
  if (!syn.ok()) return syn.status();
  s.synthesis = std::move(syn).value();
  SynthReport& r = s.report;
  r.algorithm = a.algorithm;
  r.smax = a.smax;
  r.ruleset = &s.synthesis->ruleset;
  r.analysis = synth::Analyze(*s.synthesis, *s.target);
  r.final_labels = s.synthesis->final_labels;
  r.plan = s.synthesis->plan;
  if (r.analysis->schedule_steps != r.analysis->label_depth_steps) {
    spdlog::warn("concurrent steps disagree: schedule {}, label depth {}", r.analysis->schedule_steps,
                 r.analysis->label_depth_steps);
  }
  return Status::Ok();
}

Status LoadRulesetFile(const SynthArgs& a, Subject& s) {
  if (a.check) {
    return Status::InvalidArgument("--check needs a synthesis (a target file); use --verify on a ruleset file");
  }
  auto f = LoadRuleset(a.ruleset_path);
  if (!f.ok()) return f.status();
  s.file = std::move(f).value();
  s.target = s.file->target;
  s.report.algorithm = s.file->algorithm.empty() ? "file" : s.file->algorithm;
  s.report.smax = s.file->smax;
  s.report.ruleset = &s.file->ruleset;
  return Status::Ok();
}

// --verify: every configuration of the swarm explored; a long exploration
// says how far it has come every few seconds.
Status VerifySubject(const SynthArgs& a, Subject& s, std::ostream& err) {
  synth::VerifyOptions vo;
  vo.modules = a.modules.value_or(2 * s.target->size());
  vo.max_states = a.max_states;
  vo.async = a.verify_async;
  vo.locked = a.protocol == "locked";
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  vo.progress = [&](size_t found, size_t explored) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last < std::chrono::seconds(5)) return;
    last = now;
    err << "flotilla synth: verify: " << found << " states found, " << explored << " explored ("
        << static_cast<int>(std::chrono::duration<double>(now - start).count()) << " s; --max-states "
        << a.max_states << ")\n"
        << std::flush;
  };
  auto v = synth::Verify(*s.report.ruleset, *s.target, vo);
  s.report.verify_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!v.ok()) return v.status();
  s.report.verify = std::move(v).value();
  return Status::Ok();
}

// -o and what is printed: the paper's notation, JSON or the text format.
Status Write(const SynthArgs& a, const Subject& s, std::ostream& out) {
  std::string textproto;
  if (s.synthesis && (!a.out_path.empty() || a.format == "textproto")) {
    google::protobuf::TextFormat::PrintToString(RulesetToProto(*s.synthesis, *s.target), &textproto);
  } else if (s.file && a.format == "textproto") {
    auto parsed = ReadFile(a.ruleset_path);
    if (!parsed.ok()) return parsed.status();
    textproto = *parsed;
  }
  if (!a.out_path.empty()) {
    if (!s.synthesis) return Status::InvalidArgument("-o writes a synthesized ruleset; give a target file");
    if (Status st = WriteFileAtomically(a.out_path, textproto); !st.ok()) return st;
    spdlog::info("wrote {}", a.out_path);
  }
  if (a.format == "json") {
    out << Json(s.report).dump(2) << "\n";
  } else if (a.format == "textproto") {
    out << textproto;
  } else {
    out << PaperText(s.report);
  }
  return Status::Ok();
}

}  // namespace

int RunSynth(const SynthArgs& a, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla synth: " << s.message() << "\n";
    return ExitCodeFor(s);
  };
  if (a.target_path.empty() == a.ruleset_path.empty()) {
    return fail(Status::InvalidArgument("give a target file, or --ruleset FILE"));
  }
  if (a.modules && *a.modules < 1) return fail(Status::InvalidArgument("--modules must be >= 1"));
  Subject s;
  if (Status st = a.target_path.empty() ? LoadRulesetFile(a, s) : SynthesizeTarget(a, s); !st.ok()) return fail(st);
  s.report.target = &*s.target;
  if (a.modules) s.report.modules = *a.modules;
  spdlog::debug("{} rules for {} ({} modules)", s.report.ruleset->rules().size(), s.target->name(), s.target->size());

  bool failed = false;
  if (a.check) {
    s.report.invariants = synth::CheckInvariants(*s.target, *s.synthesis);
    failed |= !s.report.invariants->empty();
  }
  if (a.verify_async && !a.verify) return fail(Status::InvalidArgument("--async goes with --verify"));
  if (a.protocol == "locked" && !a.verify_async) {
    return fail(Status::InvalidArgument("--protocol locked goes with --verify --async (instant updates never wait)"));
  }
  if (a.verify) {
    if (Status st = VerifySubject(a, s, err); !st.ok()) return fail(st);
    failed |= !s.report.verify->ok();
  }
  if (Status st = Write(a, s, out); !st.ok()) return fail(st);
  return failed ? kExitRunFailed : kExitDone;
}

}  // namespace flotilla::deploy
