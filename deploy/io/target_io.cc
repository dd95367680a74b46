#include "deploy/io/target_io.h"

namespace flotilla::deploy {

namespace {

class Locator : public synth::SourceLocator {
 public:
  explicit Locator(const SourceMap& map) : map_(map) {}
  std::string Target() const override { return map_.At("connectors"); }
  std::string Module(size_t i) const override {
    return map_.At("module", static_cast<int>(i)) + ": module " + std::to_string(i);
  }
  std::string Bond(size_t i) const override {
    return map_.At("bond", static_cast<int>(i)) + ": bond " + std::to_string(i);
  }

 private:
  const SourceMap& map_;
};

}  // namespace

StatusOr<synth::Target> TargetFromProto(const pb::Target& msg, const SourceMap& where) {
  synth::TargetSpec spec;
  spec.name = msg.name();
  spec.abstract = msg.abstract();
  if (msg.has_connectors()) spec.connectors = static_cast<int>(msg.connectors());
  for (int i = 0; i < msg.module_size(); ++i) {
    const pb::Module& m = msg.module(i);
    if (m.has_x() != m.has_y()) {
      return Status::InvalidArgument(where.At("module", i) + ": module " + std::to_string(i) +
                                     ": a cell needs both x and y");
    }
    if (m.has_x()) {
      spec.cells.push_back(std::pair{static_cast<int>(m.x()), static_cast<int>(m.y())});
    } else {
      spec.cells.push_back(std::nullopt);
    }
  }
  for (const pb::Bond& b : msg.bond()) {
    spec.bonds.push_back({static_cast<int>(b.a()), static_cast<int>(b.b()), static_cast<int>(b.slot_a()),
                          static_cast<int>(b.slot_b())});
  }
  return synth::Target::Build(spec, Locator(where));
}

StatusOr<synth::Target> LoadTarget(const std::string& path) {
  auto parsed = LoadTextproto<pb::Target>(path);
  if (!parsed.ok()) return parsed.status();
  return TargetFromProto(parsed->message, parsed->map());
}

pb::Target TargetToProto(const synth::Target& t) {
  pb::Target msg;
  msg.set_name(t.name());
  if (t.abstract()) {
    msg.set_abstract(true);
  } else {
    msg.set_connectors(static_cast<uint32_t>(t.connectors()));
  }
  const bool lattice = t.connectors() == 4 || t.connectors() == 6;
  for (int v = 0; v < t.size(); ++v) {
    pb::Module* m = msg.add_module();
    if (lattice) {
      m->set_x(static_cast<int32_t>(t.cells()[v].x));
      m->set_y(static_cast<int32_t>(t.cells()[v].y));
    }
  }
  for (const synth::Edge& e : t.edges()) {
    pb::Bond* b = msg.add_bond();
    b->set_a(static_cast<uint32_t>(e.a));
    b->set_b(static_cast<uint32_t>(e.b));
    b->set_slot_a(static_cast<uint32_t>(e.slot_a));
    b->set_slot_b(static_cast<uint32_t>(e.slot_b));
  }
  return msg;
}

}  // namespace flotilla::deploy
