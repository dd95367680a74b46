// The mirrors of the DDS types (idl/mirror.h) carry every field both ways:
// each Protobuf field set (by reflection, so a field added to the schema
// and forgotten by the mirror fails here) comes back through the bus type.
#include "idl/mirror.h"

#include <gtest/gtest.h>
#include <google/protobuf/util/message_differencer.h>

#include <cstring>
#include <set>
#include <string>

#include "idl/bus.h"

namespace flotilla::bus {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

// Every singular scalar field of `m` set to a distinct value that fits the
// bus's narrowest field (a uint8); `skip` names fields that are not on the
// bus (said why where they are listed).
void FillEveryField(Message* m, const std::set<std::string>& skip) {
  const auto* d = m->GetDescriptor();
  const auto* r = m->GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (skip.count(f->name()) || f->is_repeated()) continue;
    const int v = 2 + i;
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_UINT32: r->SetUInt32(m, f, static_cast<uint32_t>(v)); break;
      case FieldDescriptor::CPPTYPE_UINT64: r->SetUInt64(m, f, static_cast<uint64_t>(v) << 40); break;
      case FieldDescriptor::CPPTYPE_INT64: r->SetInt64(m, f, -(static_cast<int64_t>(v) << 40)); break;
      case FieldDescriptor::CPPTYPE_DOUBLE: r->SetDouble(m, f, v + 0.25); break;
      case FieldDescriptor::CPPTYPE_BOOL: r->SetBool(m, f, true); break;
      default: ADD_FAILURE() << d->name() << "." << f->name() << ": a type the test does not fill"; break;
    }
  }
}

template <typename Dds, typename Pb>
void ExpectRoundTrip(Pb p) {
  Dds s{};
  FromProto(p, &s);
  Pb back;
  ToProto(s, &back);
  std::string diff;
  google::protobuf::util::MessageDifferencer md;
  md.ReportDifferencesToString(&diff);
  EXPECT_TRUE(md.Compare(p, back)) << p.GetDescriptor()->name() << ": " << diff;
}

TEST(MirrorTest, EveryFieldOfEveryMirroredTypeComesBack) {
  pb::RobotStatus status;
  // lost and ended are not on the bus: a robot's instance state says them.
  FillEveryField(&status, {"lost", "ended"});
  for (uint32_t slot : {1u, 3u, 8u}) {
    pb::Peer* peer = status.add_peer();
    peer->set_slot(slot);
    peer->set_robot(100 + slot);
    peer->set_peer_slot(slot % 4 + 1);
  }
  ExpectRoundTrip<flotilla_dds_RobotStatus>(status);

  pb::RuleEvent event;
  FillEveryField(&event, {});
  ExpectRoundTrip<flotilla_dds_RuleEvent>(event);

  pb::PoseBlock poses;
  FillEveryField(&poses, {});
  for (int k = 0; k < 5; ++k) {
    poses.add_x_m(0.1 * k);
    poses.add_y_m(-0.2 * k);
    poses.add_yaw_rad(0.3 * k);
  }
  ExpectRoundTrip<flotilla_dds_PoseBlock>(poses);

  pb::WorldStatus world;
  FillEveryField(&world, {});
  ExpectRoundTrip<flotilla_dds_WorldStatus>(world);

  pb::Clock clock;
  FillEveryField(&clock, {});
  ExpectRoundTrip<flotilla_dds_Clock>(clock);

  pb::LatchState latch;
  FillEveryField(&latch, {});
  ExpectRoundTrip<flotilla_dds_LatchState>(latch);

  pb::LinkMessage link;
  FillEveryField(&link, {});
  ExpectRoundTrip<flotilla_dds_LinkMessage>(link);
}

TEST(MirrorTest, ABusSampleComesBackFromItsMirror) {
  flotilla_dds_RobotStatus s{};
  s.robot_id = 7;
  s.label_a = 12;
  s.label_n = 3;
  s.latched_mask = 5;
  s.bonded_mask = 1;
  s.connectors = 4;
  s.sim_time_ns = 123456789;
  s.seq = 42;
  s.busy = true;
  s.committed = 9;
  s.aborted = 2;
  s.bus_hop_us = 250;
  s.hops = 31;
  s.late_hops = 2;
  for (int k = 0; k < kMaxConnectors; ++k) s.peer[k] = kNoRobot;
  s.peer[0] = 8;
  s.peer_slot[0] = 3;
  s.peer[2] = 11;
  s.peer_slot[2] = 1;
  pb::RobotStatus p;
  ToProto(s, &p);
  ASSERT_EQ(p.peer_size(), 2) << "only the latched connectors";
  flotilla_dds_RobotStatus back{};
  FromProto(p, &back);
  EXPECT_EQ(0, std::memcmp(&s, &back, sizeof s));
}

}  // namespace
}  // namespace flotilla::bus
