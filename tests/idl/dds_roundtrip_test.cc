// The DDS topic type crosses a real Cyclone DDS domain unchanged: written by
// one participant's writer, taken by a reader, on this test's own domain id.
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "flotilla.h"

namespace {

constexpr dds_domainid_t kDomain = 23;  // tests/README.md lists every test's domain id

TEST(DdsRoundTripTest, RobotStatusCrossesTheBus) {
  // The project's loopback configuration (toolchain.md section 1).
  setenv("CYCLONEDDS_URI", "file://" FLOTILLA_SOURCE_DIR "/deploy/cyclonedds.xml", 1);
  const dds_entity_t pp = dds_create_participant(kDomain, nullptr, nullptr);
  ASSERT_GT(pp, 0) << dds_strretcode(pp);
  const dds_entity_t topic = dds_create_topic(pp, &flotilla_dds_RobotStatus_desc, "flotilla_robot_status", nullptr, nullptr);
  ASSERT_GT(topic, 0) << dds_strretcode(topic);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t reader = dds_create_reader(pp, topic, qos, nullptr);
  const dds_entity_t writer = dds_create_writer(pp, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(reader, 0) << dds_strretcode(reader);
  ASSERT_GT(writer, 0) << dds_strretcode(writer);

  // Wait until the writer sees the reader.
  ASSERT_EQ(dds_set_status_mask(writer, DDS_PUBLICATION_MATCHED_STATUS), DDS_RETCODE_OK);
  const dds_entity_t ws = dds_create_waitset(pp);
  ASSERT_EQ(dds_waitset_attach(ws, writer, writer), DDS_RETCODE_OK);
  dds_publication_matched_status_t matched{};
  for (int i = 0; i < 50 && matched.current_count == 0; ++i) {
    dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(100));
    dds_get_publication_matched_status(writer, &matched);
  }
  ASSERT_EQ(matched.current_count, 1u);
  dds_waitset_detach(ws, writer);

  flotilla_dds_RobotStatus sent{};
  sent.robot_id = 17;
  sent.label_a = 12;
  sent.label_n = 3;
  sent.latched_mask = 0b0101;
  sent.connectors = 4;
  sent.sim_time_ns = 123456789012LL;
  sent.seq = 42;
  ASSERT_EQ(dds_write(writer, &sent), DDS_RETCODE_OK);

  const dds_entity_t rc = dds_create_readcondition(reader, DDS_ANY_STATE);
  ASSERT_EQ(dds_waitset_attach(ws, rc, reader), DDS_RETCODE_OK);
  flotilla_dds_RobotStatus got{};
  void* samples[1] = {&got};
  dds_sample_info_t info[1];
  dds_return_t n = 0;
  for (int i = 0; i < 50 && n <= 0; ++i) {
    dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(100));
    n = dds_take(reader, samples, info, 1, 1);
  }
  ASSERT_EQ(n, 1);
  ASSERT_TRUE(info[0].valid_data);
  EXPECT_EQ(got.robot_id, 17u);
  EXPECT_EQ(got.label_a, 12u);
  EXPECT_EQ(got.label_n, 3);
  EXPECT_EQ(got.latched_mask, 0b0101);
  EXPECT_EQ(got.connectors, 4);
  EXPECT_EQ(got.seq, 42u);
  EXPECT_EQ(got.sim_time_ns, 123456789012LL);
  dds_delete(pp);
}

}  // namespace
