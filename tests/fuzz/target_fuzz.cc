// Target files (idl/flotilla.proto Target, text format) as `flotilla synth`
// reads them. Property: a target that loads, written back and read again,
// is the same target; small ones synthesize under RGS.
#include <google/protobuf/text_format.h>

#include "deploy/io/target_io.h"
#include "synth/synthesis.h"
#include "tests/fuzz/fuzz_files.h"

using namespace flotilla;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  pb::Target msg;
  google::protobuf::TextFormat::ParseInfoTree tree;
  if (!deploy::ParseTextproto("fuzz.textproto", fuzz::AsString(data, size), &msg, &tree).ok()) return 0;
  auto t = deploy::TargetFromProto(msg, deploy::SourceMap("fuzz.textproto", &tree, pb::Target::descriptor()));
  if (!t.ok()) return 0;
  const pb::Target back = deploy::TargetToProto(*t);
  auto again = deploy::TargetFromProto(back, deploy::SourceMap("again", nullptr, nullptr));
  FUZZ_ASSERT(again.ok());
  FUZZ_ASSERT(again->size() == t->size() && again->edges().size() == t->edges().size());
  if (t->size() <= 8) {
    synth::SynthOptions o;
    auto s = synth::Synthesize(*t, o);
    FUZZ_ASSERT(s.ok());
  }
  return 0;
}
