#include "idl/bus.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace flotilla::bus {

namespace {

const dds_topic_descriptor_t* Descriptor(Topic t) {
  switch (t) {
    case Topic::kRobotStatus: return &flotilla_dds_RobotStatus_desc;
    case Topic::kClock: return &flotilla_dds_Clock_desc;
    case Topic::kLatchState: return &flotilla_dds_LatchState_desc;
    case Topic::kLatchRequest: return &flotilla_dds_LatchRequest_desc;
    case Topic::kLink: return &flotilla_dds_LinkMessage_desc;
    case Topic::kRuleEvent: return &flotilla_dds_RuleEvent_desc;
    case Topic::kPose: return &flotilla_dds_PoseBlock_desc;
    case Topic::kWorldStatus: return &flotilla_dds_WorldStatus_desc;
    case Topic::kRunControl: return &flotilla_dds_RunControl_desc;
    case Topic::kRunInfo: return &flotilla_dds_RunInfo_desc;
    case Topic::kRoster: return &flotilla_dds_Roster_desc;
    case Topic::kTimeGrant: return &flotilla_dds_TimeGrant_desc;
    case Topic::kTimeReport: return &flotilla_dds_TimeReport_desc;
    case Topic::kIntervention: return &flotilla_dds_InterventionEvent_desc;
  }
  return nullptr;
}

constexpr int kTopics = 14;

}  // namespace

const char* TopicName(Topic t) {
  switch (t) {
    case Topic::kRobotStatus: return "flotilla_robot_status";
    case Topic::kClock: return "flotilla_clock";
    case Topic::kLatchState: return "flotilla_latch_state";
    case Topic::kLatchRequest: return "flotilla_latch_request";
    case Topic::kLink: return "flotilla_link";
    case Topic::kRuleEvent: return "flotilla_rule_event";
    case Topic::kPose: return "flotilla_pose";
    case Topic::kWorldStatus: return "flotilla_world_status";
    case Topic::kRunControl: return "flotilla_run_control";
    case Topic::kRunInfo: return "flotilla_run_info";
    case Topic::kRoster: return "flotilla_roster";
    case Topic::kTimeGrant: return "flotilla_time_grant";
    case Topic::kTimeReport: return "flotilla_time_report";
    case Topic::kIntervention: return "flotilla_intervention";
  }
  return "";
}

std::string HostPartition(int host, int group) { return "h" + std::to_string(host / std::max(1, group)); }

int MailboxGroup(int processes, bool hub) {
  if (!hub || processes <= 1) return 1;
  return std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(processes)) / 2)));
}

namespace {

// The participant QoS that turns Cyclone's security plugins on (the
// properties of the DDS Security specification, with Cyclone's library
// names): one participant's credentials, not the whole domain's.
dds_qos_t* SecurityQos(const SecurityFiles& f) {
  dds_qos_t* q = dds_create_qos();
  auto file = [](const std::string& path) { return "file:" + path; };
  const std::pair<const char*, std::string> props[] = {
      {"dds.sec.auth.library.path", "dds_security_auth"},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.auth.identity_ca", file(f.identity_ca)},
      {"dds.sec.auth.identity_certificate", file(f.certificate)},
      {"dds.sec.auth.private_key", file(f.private_key)},
      {"dds.sec.crypto.library.path", "dds_security_crypto"},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
      {"dds.sec.access.library.path", "dds_security_ac"},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.access.permissions_ca", file(f.permissions_ca)},
      {"dds.sec.access.governance", file(f.governance)},
      {"dds.sec.access.permissions", file(f.permissions)},
  };
  for (const auto& [name, value] : props) dds_qset_prop(q, name, value.c_str());
  return q;
}

}  // namespace

StatusOr<Participant> Participant::Create(uint32_t domain, BusOptions options) {
  Participant p;
  dds_qos_t* q = options.security ? SecurityQos(*options.security) : nullptr;
  const dds_entity_t pp = dds_create_participant(domain, q, nullptr);
  if (q) dds_delete_qos(q);
  if (pp < 0 && options.security) {
    return Status::Unavailable("cannot create a secure DDS participant on domain " + std::to_string(domain) + ": " +
                               dds_strretcode(pp) + " (its credentials, " + options.security->certificate +
                               " and " + options.security->permissions + ", were refused: see the log)");
  }
  if (pp < 0) {
    return Status::Unavailable("cannot create a DDS participant on domain " + std::to_string(domain) + ": " +
                            dds_strretcode(pp) + " (is CYCLONEDDS_URI a valid configuration, and are the domain's UDP ports, from " + std::to_string(7400 + 250 * domain) + ", free?)");
  }
  p.pp_ = Entity(pp);
  p.o_ = options;
  p.topics_.assign(kTopics, 0);
  return p;
}

dds_entity_t Participant::TopicEntity(Topic t) {
  dds_entity_t& e = topics_[static_cast<int>(t)];
  if (e <= 0) e = dds_create_topic(pp_.get(), Descriptor(t), TopicName(t), nullptr, nullptr);
  return e;
}

// The QoS table of idl/README.md.
dds_qos_t* Participant::Qos(Topic t, bool writer, const std::vector<std::string>& partitions) const {
  dds_qos_t* q = dds_create_qos();
  const dds_duration_t block = DDS_SECS(1);
  switch (t) {
    case Topic::kRobotStatus:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC,
                          static_cast<dds_duration_t>(o_.liveliness_lease_s * 1e9));
      break;
    case Topic::kClock:
      // Its writer's liveliness is the world's: a killed world is seen
      // within the lease, not the participant's (Cyclone's 10 s).
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC,
                          static_cast<dds_duration_t>(o_.liveliness_lease_s * 1e9));
      break;
    case Topic::kWorldStatus:
    case Topic::kRunControl:
    case Topic::kRunInfo:
    case Topic::kRoster:
    case Topic::kTimeGrant:
    case Topic::kTimeReport:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case Topic::kIntervention:
      // Every one, to a monitor that joins late too: a run has a handful.
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      break;
    case Topic::kLatchState:
    case Topic::kLatchRequest:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      break;
    case Topic::kRuleEvent:
      // Durable: a process stopped past the world's lease, back before the
      // world's endpoints are matched again on both sides, would lose what
      // it wrote meanwhile (a label reset); the world drops the repeats.
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      break;
    case Topic::kLink:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
      break;
    case Topic::kPose:
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
  }
  if (!writer && t == Topic::kRunControl) {
    // Commands come in bursts (pause, then a new factor): a reader keeps
    // them all until taken. History is not part of the match.
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 32);
  }
  if (!writer && (t == Topic::kRobotStatus || t == Topic::kClock)) {
    // Readers accept any lease up to the writers' (requested <= offered).
    dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_INFINITY);
  }
  if (!partitions.empty()) {
    std::vector<const char*> names;
    for (const std::string& p : partitions) names.push_back(p.c_str());
    dds_qset_partition(q, static_cast<uint32_t>(names.size()), names.data());
  }
  return q;
}

StatusOr<Entity> Participant::MakeReader(Topic t, dds_qos_t* q) {
  const dds_entity_t topic = TopicEntity(t);
  if (topic < 0) {
    dds_delete_qos(q);
    return Status::Unavailable(std::string("cannot create topic ") + TopicName(t) + ": " + dds_strretcode(topic));
  }
  const dds_entity_t r = dds_create_reader(pp_.get(), topic, q, nullptr);
  dds_delete_qos(q);
  if (r < 0) return Status::Unavailable(std::string("cannot create a reader of ") + TopicName(t) + ": " + dds_strretcode(r));
  return Entity(r);
}

StatusOr<Entity> Participant::Reader(Topic t, const std::vector<std::string>& partitions) {
  return MakeReader(t, Qos(t, false, partitions));
}

StatusOr<Entity> Participant::ObserverReader(Topic t, const std::vector<std::string>& partitions) {
  dds_qos_t* q = Qos(t, false, partitions);
  switch (t) {
    case Topic::kLatchState:
    case Topic::kLatchRequest:
    case Topic::kRuleEvent:
      // Their writers keep all until acknowledged: a reliable observer that
      // stalls or dies would fill their caches and block them. Volatile: a
      // late joiner learns the run from statuses, not from every past event.
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 4096);
      break;
    default: break;  // keep-last writers overwrite: a slow reader holds nobody back
  }
  return MakeReader(t, q);
}

StatusOr<Entity> Participant::RecorderReader(Topic t, const std::vector<std::string>& partitions) {
  dds_qos_t* q = Qos(t, false, partitions);  // reliable and transient local, as the writers
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 4096);
  return MakeReader(t, q);
}

StatusOr<Entity> Participant::Writer(Topic t, const std::vector<std::string>& partitions) {
  const dds_entity_t topic = TopicEntity(t);
  if (topic < 0) return Status::Unavailable(std::string("cannot create topic ") + TopicName(t) + ": " + dds_strretcode(topic));
  dds_qos_t* q = Qos(t, true, partitions);
  if (o_.identity.role != Role::kUnknown) {
    const std::string id = EncodeIdentity(o_.identity);
    dds_qset_userdata(q, id.data(), id.size());
  }
  const dds_entity_t w = dds_create_writer(pp_.get(), topic, q, nullptr);
  dds_delete_qos(q);
  if (w < 0) return Status::Unavailable(std::string("cannot create a writer of ") + TopicName(t) + ": " + dds_strretcode(w));
  return Entity(w);
}

int MatchedReaders(dds_entity_t writer) {
  dds_publication_matched_status_t s{};
  if (dds_get_publication_matched_status(writer, &s) != DDS_RETCODE_OK) return 0;
  return static_cast<int>(s.current_count);
}

namespace {

// Calls f(endpoint) for every reader the writer has matched.
template <typename F>
void ForMatchedReaders(dds_entity_t writer, F&& f) {
  std::vector<dds_instance_handle_t> handles(256);
  dds_return_t n = dds_get_matched_subscriptions(writer, handles.data(), handles.size());
  if (n > static_cast<dds_return_t>(handles.size())) {
    handles.resize(static_cast<size_t>(n));
    n = dds_get_matched_subscriptions(writer, handles.data(), handles.size());
  }
  for (dds_return_t i = 0; i < n && i < static_cast<dds_return_t>(handles.size()); ++i) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(writer, handles[i]);
    if (!e) continue;
    f(*e);
    dds_builtintopic_free_endpoint(e);
  }
}

bool SameGuid(const dds_guid_t& a, const dds_guid_t& b) { return std::memcmp(a.v, b.v, sizeof a.v) == 0; }

}  // namespace

int MatchedReadersNaming(dds_entity_t writer, const std::string& partition) {
  int count = 0;
  ForMatchedReaders(writer, [&](const dds_builtintopic_endpoint_t& e) {
    uint32_t n = 0;
    char** names = nullptr;
    if (!e.qos || !dds_qget_partition(e.qos, &n, &names)) return;
    bool named = false;
    for (uint32_t k = 0; k < n; ++k) {
      named = named || partition == names[k];
      dds_free(names[k]);
    }
    dds_free(names);
    count += named;
  });
  return count;
}

bool StillMatched(dds_entity_t reader, dds_instance_handle_t publication) {
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader, publication);
  if (!e) return false;
  dds_builtintopic_free_endpoint(e);
  return true;
}

int MatchedReadersOfWritersTo(dds_entity_t writer, dds_entity_t reader) {
  // The participants of the writers the reader has matched.
  std::vector<dds_guid_t> writers;
  std::vector<dds_instance_handle_t> handles(1024);
  dds_return_t n = dds_get_matched_publications(reader, handles.data(), handles.size());
  if (n > static_cast<dds_return_t>(handles.size())) {
    handles.resize(static_cast<size_t>(n));
    n = dds_get_matched_publications(reader, handles.data(), handles.size());
  }
  for (dds_return_t i = 0; i < n && i < static_cast<dds_return_t>(handles.size()); ++i) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader, handles[i]);
    if (!e) continue;
    writers.push_back(e->participant_key);
    dds_builtintopic_free_endpoint(e);
  }
  int count = 0;
  ForMatchedReaders(writer, [&](const dds_builtintopic_endpoint_t& e) {
    for (const dds_guid_t& g : writers) {
      if (SameGuid(g, e.participant_key)) {
        ++count;
        return;
      }
    }
  });
  return count;
}

}  // namespace flotilla::bus
