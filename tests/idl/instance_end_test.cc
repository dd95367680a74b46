// How Cyclone DDS tells a reader that a writer of an instance is gone, on a
// real domain: what the world's robot status handling (world_discovery.cc)
// relies on to give a dead robot up. The robots' status QoS, bus::Participant.
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>

#include "idl/bus.h"

namespace flotilla {
namespace {

constexpr uint32_t kDomain = 4;  // tests/README.md lists every test's domain id

struct Taken {
  bool valid = false;
  dds_instance_state_t state = DDS_IST_ALIVE;
  dds_instance_handle_t publication = 0;
};

class InstanceEndTest : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("CYCLONEDDS_URI", "file://" FLOTILLA_SOURCE_DIR "/deploy/cyclonedds.xml", 1);
    auto r = bus::Participant::Create(kDomain);
    ASSERT_TRUE(r.ok()) << r.status();
    world_.emplace(std::move(*r));
    auto rd = world_->Reader(bus::Topic::kRobotStatus, {});
    ASSERT_TRUE(rd.ok()) << rd.status();
    reader_.emplace(std::move(*rd));
    auto w = bus::Participant::Create(kDomain);
    ASSERT_TRUE(w.ok()) << w.status();
    robot_.emplace(std::move(*w));
    auto wr = robot_->Writer(bus::Topic::kRobotStatus, {});
    ASSERT_TRUE(wr.ok()) << wr.status();
    writer_.emplace(std::move(*wr));
    ASSERT_TRUE(WaitMatched(1));
  }

  bool WaitMatched(uint32_t count) {
    dds_subscription_matched_status_t m{};
    for (int i = 0; i < 100; ++i) {
      dds_get_subscription_matched_status(reader_->get(), &m);
      if (m.current_count == count) return true;
      dds_sleepfor(DDS_MSECS(20));
    }
    return false;
  }

  void Write() {
    flotilla_dds_RobotStatus s{};
    s.robot_id = 3;
    s.connectors = 4;
    ASSERT_EQ(dds_write(writer_->get(), &s), DDS_RETCODE_OK);
    ASSERT_TRUE(WaitSample());
  }

  // Waits (bounded) for a sample there in these states, without reading it.
  bool WaitSample(uint32_t states = DDS_ANY_STATE) {
    const dds_entity_t ws = dds_create_waitset(world_->get());
    const dds_entity_t rc = dds_create_readcondition(reader_->get(), states);
    dds_waitset_attach(ws, rc, 0);
    const bool got = dds_waitset_wait(ws, nullptr, 0, DDS_SECS(2)) > 0;
    dds_delete(rc);
    dds_delete(ws);
    return got;
  }

  std::vector<Taken> TakeAll() {
    std::vector<Taken> out;
    bus::TakeAll<flotilla_dds_RobotStatus>(reader_->get(), [&](const flotilla_dds_RobotStatus&,
                                                               const dds_sample_info_t& info) {
      out.push_back({info.valid_data, info.instance_state, info.publication_handle});
    });
    return out;
  }

  bool Matched(dds_instance_handle_t publication) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader_->get(), publication);
    if (e) dds_builtintopic_free_endpoint(e);
    return e != nullptr;
  }

  std::optional<bus::Participant> world_, robot_;
  std::optional<bus::Entity> reader_, writer_;
};

TEST_F(InstanceEndTest, AWriterGoneAfterItsLastSampleWasTakenLeavesASampleOfItsOwn) {
  Write();
  const std::vector<Taken> before = TakeAll();
  ASSERT_EQ(before.size(), 1u);
  const dds_instance_handle_t publication = before[0].publication;
  writer_.reset();  // the process ends: its writer and participant go
  robot_.reset();
  ASSERT_TRUE(WaitMatched(0));
  ASSERT_TRUE(WaitSample());
  const std::vector<Taken> after = TakeAll();
  ASSERT_EQ(after.size(), 1u);
  EXPECT_FALSE(after[0].valid);
  EXPECT_NE(after[0].state, DDS_IST_ALIVE);
  EXPECT_FALSE(Matched(publication));
}

// The case that once left a killed robot counted alive to the run's end:
// no sample of the end's own, the unread data sample carries it.
TEST_F(InstanceEndTest, AWriterGoneBeforeItsLastSampleWasTakenEndsThatSampleInstead) {
  Write();
  writer_.reset();
  robot_.reset();
  ASSERT_TRUE(WaitMatched(0));
  const std::vector<Taken> after = TakeAll();
  ASSERT_EQ(after.size(), 1u);
  EXPECT_TRUE(after[0].valid);
  EXPECT_NE(after[0].state, DDS_IST_ALIVE);
  EXPECT_FALSE(Matched(after[0].publication));
}

// Another process's dispose of the robot's instance while the robot lives:
// the data sample's writer is still matched, so the world does not take it
// for the robot's end.
TEST_F(InstanceEndTest, ADisposeByAnotherWriterLeavesTheRobotsWriterMatched) {
  auto other = bus::Participant::Create(kDomain);
  ASSERT_TRUE(other.ok()) << other.status();
  auto ow = other->Writer(bus::Topic::kRobotStatus, {});
  ASSERT_TRUE(ow.ok()) << ow.status();
  ASSERT_TRUE(WaitMatched(2));
  Write();
  flotilla_dds_RobotStatus s{};
  s.robot_id = 3;
  ASSERT_EQ(dds_dispose(ow->get(), &s), DDS_RETCODE_OK);
  ASSERT_TRUE(WaitSample(DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_NOT_ALIVE_DISPOSED_INSTANCE_STATE));
  const std::vector<Taken> after = TakeAll();
  ASSERT_FALSE(after.empty());
  EXPECT_TRUE(after[0].valid);
  EXPECT_EQ(after[0].state, DDS_IST_NOT_ALIVE_DISPOSED);
  EXPECT_TRUE(Matched(after[0].publication));
}

}  // namespace
}  // namespace flotilla
