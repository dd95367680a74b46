// Ruleset files (idl/flotilla.proto Ruleset, text format) as `flotilla sim`,
// `run` and `synth --verify` read them, with the quick verification that
// `sim` and `run` do before they run a file.
#include <google/protobuf/text_format.h>

#include "deploy/io/ruleset_check.h"
#include "deploy/io/ruleset_io.h"
#include "tests/fuzz/fuzz_files.h"

using namespace flotilla;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  pb::Ruleset msg;
  google::protobuf::TextFormat::ParseInfoTree tree;
  if (!deploy::ParseTextproto("fuzz.textproto", fuzz::AsString(data, size), &msg, &tree).ok()) return 0;
  auto rs = deploy::RulesetFromProto(msg, deploy::SourceMap("fuzz.textproto", &tree, pb::Ruleset::descriptor()));
  if (!rs.ok()) return 0;
  if (rs->target.size() <= 10) deploy::RulesetWarnings(rs->ruleset, rs->target, "fuzz.textproto");
  return 0;
}
