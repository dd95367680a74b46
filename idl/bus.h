// A thin RAII layer over Cyclone DDS's C API for flotilla's processes: a
// participant on the run's domain, the topics of idl/flotilla.idl with the
// QoS that idl/README.md gives (and why), readers and writers in
// partitions, and a take loop. For the DDS adapters only.
#pragma once

#include <dds/dds.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "flotilla.h"
#include "idl/sender.h"
#include "synth/status.h"

namespace flotilla::bus {

enum class Topic {
  kRobotStatus,
  kClock,
  kLatchState,
  kLatchRequest,
  kLink,
  kRuleEvent,
  kPose,
  kWorldStatus,
  kRunControl,
  kRunInfo,
  kRoster,
  kTimeGrant,
  kTimeReport,
  kIntervention,
};
const char* TopicName(Topic t);

// The partition of everything addressed to the robots of host (process) k,
// latch states and link messages: "h" and k / group. Writer-side selection:
// a writer in "h7" sends only to the processes that read "h7". A group of
// one (all-to-all discovery) is a partition a process. Under hub discovery
// every process discovers every writer of the world, one per partition and
// topic: a partition a process made that N x 2N endpoint announcements
// (128,000 at 250 processes, seconds of both cores), so processes share a
// partition in groups of MailboxGroup, and drop what is for the others.
std::string HostPartition(int host, int group = 1);
// Processes a partition for a swarm of `processes`: 1 unless `hub`, then
// about sqrt(processes) / 2 (8 at 250: 32 writers of the world a topic, a
// sample read by 8 processes).
int MailboxGroup(int processes, bool hub);
// The partitions there are: ceil(processes / group).
inline int Mailboxes(int processes, int group) { return (processes + group - 1) / group; }
inline constexpr const char* kWorldPartition = "world";  // what only the world reads
inline constexpr int kRosterBlock = 256;  // processes a Roster sample binds, at most
inline constexpr uint8_t kResetEvent = 3;     // RuleEvent.kind of a label reset (after link, update, unlink)
// RuleEvent.kind 4, written by the world: robot's connector `slot` lost its
// bond to `peer`'s connector `before_n` without an unlink rule.
inline constexpr uint8_t kBondLostEvent = 4;
// RuleEvent.kind 5 and 6, written by the world, so that a history rebuilt
// from a recording has them too: robot given up for dead (its process's
// liveliness lost), and robot back with its initial label in a process
// started again (swarm.restart "fresh").
inline constexpr uint8_t kGivenUpEvent = 5;
inline constexpr uint8_t kRestartedEvent = 6;
inline constexpr uint32_t kNoRobot = 0xFFFFFFFFu;  // RobotStatus.peer of a connector not latched
inline constexpr int kMaxConnectors = 8;          // RobotStatus's masks and peer arrays
inline constexpr int kPoseBlock = 32;             // poses in a PoseBlock

// Clock.state and WorldStatus.state.
enum ClockState : uint8_t { kWaiting = 0, kRunning = 1, kStopped = 2, kPaused = 3 };
// RunControl.command.
// kObserverReady: a monitor started with the run hears every process's
// writers (the world waits for it before starting the clock).
// kIntervene: the intervention it carries, now (docs/interventions.md).
enum Command : uint8_t { kStop = 1, kPause = 2, kResume = 3, kSetFactor = 4, kObserverReady = 5, kIntervene = 6 };
inline constexpr double kMaxRealTimeFactor = 1e6;  // a factor a run may be set to, at most

// Owns one DDS entity (deleted with its children).
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t e) : e_(e) {}
  ~Entity() { Reset(); }
  Entity(Entity&& o) noexcept : e_(std::exchange(o.e_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      Reset();
      e_ = std::exchange(o.e_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  dds_entity_t get() const { return e_; }
  explicit operator bool() const { return e_ > 0; }
  void Reset() {
    if (e_ > 0) dds_delete(e_);
    e_ = 0;
  }

 private:
  dds_entity_t e_ = 0;
};

// A participant's DDS Security credentials (DDS Security 1.1, Cyclone's
// builtin plugins): paths of PEM and S/MIME files, as the launcher writes
// them for a run (deploy/launch/run_security.h).
struct SecurityFiles {
  std::string identity_ca;   // the CA that signed every identity (the run's)
  std::string certificate;   // this participant's identity
  std::string private_key;
  std::string permissions_ca;
  std::string governance;    // signed by permissions_ca
  std::string permissions;   // this participant's grant, signed by permissions_ca
};

struct BusOptions {
  double liveliness_lease_s = 1.0;  // robot status writers: a dead robot is noticed this long after
  Identity identity;                // written on every writer (idl/sender.h)
  // With credentials, the participant authenticates, and may join and
  // write and read only as its permissions allow; without, it is open (and
  // meets no secure participant).
  std::optional<SecurityFiles> security;
};

class Participant {
 public:
  // On `domain`, configured by CYCLONEDDS_URI (deploy/cyclonedds.xml).
  static StatusOr<Participant> Create(uint32_t domain, BusOptions options = {});

  dds_entity_t get() const { return pp_.get(); }
  const Identity& identity() const { return o_.identity; }
  dds_guid_t guid() const { return GuidOf(pp_.get()); }
  StatusOr<Entity> Reader(Topic t, const std::vector<std::string>& partitions);
  // A reader that never holds a writer back (best effort, whatever the
  // topic's reliability): for observers, which must not slow a run.
  StatusOr<Entity> ObserverReader(Topic t, const std::vector<std::string>& partitions);
  // A recorder's reader of rule events: reliable (a burst loses none) and
  // durable (what a writer wrote before it matched this reader on its side
  // comes too: discovery is not symmetric), but keep-last on its side, so
  // that it acknowledges what it receives, taken or not; only a recorder
  // that stops answering holds the writers back, until its lease ends. A
  // new match delivers the writer's history again: readers drop repeats.
  StatusOr<Entity> RecorderReader(Topic t, const std::vector<std::string>& partitions);
  StatusOr<Entity> Writer(Topic t, const std::vector<std::string>& partitions);

 private:
  Participant() = default;
  dds_entity_t TopicEntity(Topic t);
  dds_qos_t* Qos(Topic t, bool writer, const std::vector<std::string>& partitions) const;
  StatusOr<Entity> MakeReader(Topic t, dds_qos_t* q);

  Entity pp_;
  BusOptions o_;
  std::vector<dds_entity_t> topics_;  // by Topic; children of the participant
};

// Takes every available sample of type T from `reader`, calling f(sample,
// info) for each (valid or not: info.valid_data tells), and returns how many.
// Fixed-size types only (the samples are the caller's, uninitialized); a
// type with a sequence (RunInfo, TimeGrant, TimeReport) is taken with TakeLoaned.
template <typename T, typename F>
int TakeAll(dds_entity_t reader, F&& f) {
  constexpr int kBatch = 64;
  T samples[kBatch];
  void* ptrs[kBatch];
  dds_sample_info_t info[kBatch];
  for (int i = 0; i < kBatch; ++i) ptrs[i] = &samples[i];
  int total = 0;
  for (;;) {
    const dds_return_t n = dds_take(reader, ptrs, info, kBatch, kBatch);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) f(samples[i], info[i]);
    total += n;
    if (n < kBatch) break;
  }
  return total;
}

// As TakeAll, for types with sequences: the samples are Cyclone's, loaned.
template <typename T, typename F>
int TakeLoaned(dds_entity_t reader, F&& f) {
  constexpr int kBatch = 8;
  int total = 0;
  for (;;) {
    void* samples[kBatch] = {};
    dds_sample_info_t info[kBatch];
    const dds_return_t n = dds_take(reader, samples, info, kBatch, kBatch);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) f(*static_cast<const T*>(samples[i]), info[i]);
    dds_return_loan(reader, samples, n);
    total += n;
    if (n < kBatch) break;
  }
  return total;
}

// How many readers the writer has matched.
int MatchedReaders(dds_entity_t writer);
// How many of them name `partition` itself among their partitions (not
// only a wildcard that covers it): the processes a partition is for, not
// observers that read every partition ("h*").
int MatchedReadersNaming(dds_entity_t writer, const std::string& partition);
// How many of them belong to a participant that also writes to `reader`
// (e.g. a clock reader in a process that publishes robot status: a robot's
// process, not an observer).
int MatchedReadersOfWritersTo(dds_entity_t writer, dds_entity_t reader);
// Whether the reader still has the publication matched: a writer whose
// process has gone is unmatched (tests/idl/instance_end_test.cc).
bool StillMatched(dds_entity_t reader, dds_instance_handle_t publication);

}  // namespace flotilla::bus
