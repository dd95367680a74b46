// Every file schema survives binary and text serialization unchanged.
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include "flotilla.pb.h"

namespace flotilla::pb {
namespace {

template <typename Msg>
void ExpectRoundTrip(const Msg& m) {
  Msg binary;
  ASSERT_TRUE(binary.ParseFromString(m.SerializeAsString()));
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(m, binary));
  std::string text;
  ASSERT_TRUE(google::protobuf::TextFormat::PrintToString(m, &text));
  Msg from_text;
  ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(text, &from_text)) << text;
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(m, from_text)) << text;
}

Target Dimer() {
  Target t;
  t.set_name("dimer");
  t.set_connectors(4);
  Module* a = t.add_module();
  a->set_x(0);
  a->set_y(0);
  Module* b = t.add_module();
  b->set_x(-1);
  b->set_y(0);
  Bond* bond = t.add_bond();
  bond->set_a(0);
  bond->set_b(1);
  bond->set_slot_a(3);
  bond->set_slot_b(1);
  return t;
}

TEST(ProtoRoundTripTest, Target) { ExpectRoundTrip(Dimer()); }

TEST(ProtoRoundTripTest, Ruleset) {
  Ruleset r;
  r.set_name("dimer");
  r.set_connectors(4);
  r.set_algorithm("rgs");
  r.set_smax(2);
  Rule* rule = r.add_rule();
  rule->set_kind(Rule::LINK);
  rule->mutable_r1()->set_a(1);
  rule->mutable_r1()->set_h(1);
  rule->mutable_r2()->set_a(2);
  rule->mutable_r2()->set_h(1);
  rule->set_p(0.5);
  Rule* rev = r.add_rule();
  rev->set_kind(Rule::UPDATE);
  rev->set_reverse(true);
  *r.mutable_target() = Dimer();
  ExpectRoundTrip(r);
}

TEST(ProtoRoundTripTest, Scenario) {
  Scenario s;
  s.set_name("paper chain");
  s.set_target_file("../targets/chain6.textproto");
  s.mutable_synthesis()->set_algorithm("rgs");
  s.mutable_synthesis()->set_smax(2);
  s.mutable_synthesis()->add_flip(4);
  s.set_modules(24);
  s.set_runs(100);
  s.set_seed(7);
  s.mutable_microscopic()->set_mode(Microscopic::PW_EDGE);
  s.mutable_microscopic()->set_p_rev(0.01);
  s.mutable_stop()->set_target_yield(4);
  ExpectRoundTrip(s);
}

TEST(ProtoRoundTripTest, RecordingMessages) {
  RobotStatus r;
  r.set_robot_id(3);
  r.set_label_a(5);
  r.set_label_n(2);
  r.set_bonded_mask(6);
  Peer* p = r.add_peer();
  p->set_slot(2);
  p->set_robot(4);
  p->set_peer_slot(4);
  r.set_sim_time_ns(12'500'000'000);
  ExpectRoundTrip(r);
  PoseBlock b;
  b.set_first_robot(32);
  for (double v : {0.25, -0.1, 1.5}) b.add_x_m(v);
  ExpectRoundTrip(b);
}

}  // namespace
}  // namespace flotilla::pb
