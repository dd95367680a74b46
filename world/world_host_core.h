// The process world's host (world_host.h) as the state its stages share:
// one class, its methods in a file a concern, as Cyclone's own core splits
// a participant's life: world_host_core.cc (set-up, the real-time loop,
// WorldHost::Create),
// world_discovery.cc (who is there, the roster, the run's description),
// world_latches.cc (contacts, latch requests, rule events), world_relay.cc
// (link messages forwarded on the receive thread), world_controls.cc (run
// controls), world_rounds.cc (virtual time), world_reporting.cc (the clock,
// the world's status, poses, the end). Private to world/.
#pragma once

#include <spdlog/spdlog.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <queue>
#include <set>
#include "agent/sample_checks.h"
#include "agent/sample_limits.h"
#include "agent/sim_clock.h"
#include "idl/bus.h"
#include "idl/control_auth.h"
#include "idl/host_clock.h"
#include "idl/rejections.h"
#include "idl/sender.h"
#include "world/latch_table.h"
#include "world/run_recorder.h"
#include "world/world_host.h"

namespace flotilla::world::host {

// The clock is written at once when it changes (a start, a pause, a new
// factor) and again this often (wall) whatever: a robot on the world's host
// computes time from the segment exactly, one elsewhere extrapolates from
// the newest sample, whose error is its latency times the factor however
// often it comes; so a second, not 100 times a second, which woke every idle
// robot process (and its receive thread, and the world's) for nothing.
constexpr int64_t kClockRefreshNs = 1'000'000'000;
constexpr int64_t kStatusPeriodNs = 200'000'000;  // world status, wall
constexpr int64_t kMaxCatchUpNs = 20'000'000;     // environment steps between serving the bus, wall
constexpr int64_t kMaxWaitNs = 10'000'000;

inline int64_t ToNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }
inline double ToS(int64_t ns) { return static_cast<double>(ns) * 1e-9; }

class Host final : public WorldHost {
 public:
  Host(const WorldConfig& c, bus::Participant pp, std::unique_ptr<Environment> env)
      : c_(c), pp_(std::move(pp)), env_(std::move(env)), table_(*c.target, c.modules),
        recorder_(*c.rules, c.modules, true), hosts_((c.modules + c.robots_per_host - 1) / c.robots_per_host),
        seen_(c.modules, 0), killed_(c.modules, 0), hop_counts_(static_cast<size_t>(c.modules)), limits_(*c.rules, c.modules), self_(pp_.guid()), host_pp_(hosts_),
        event_seq_(hosts_) {
    if (c.control_key) control_.emplace(*c.control_key);
  }
  // The relay listener reads this host's writers: it must stop first.
  ~Host() override {
    if (relay_r_) dds_set_listener(relay_r_.get(), nullptr);
  }

  Status Init();

  WorldReport Run(const std::atomic<bool>& stop) override;

 private:
  // Run's phases.
  std::optional<WorldEnd> Discover(const std::atomic<bool>& stop);
  WorldEnd RunClock(const std::atomic<bool>& stop);
  bool CatchUp(int64_t wall, std::vector<Touch>& touches);
  void SleepUntilDue();
  // The yield at each sampling time up to now (simulated).
  void Sample(double& next_sample);

  // Virtual time (agent/PROTOCOL.md, "Virtual time"): rounds. The world
  // steps its own events up to the earliest time a process has something
  // due (stopping at the first that tells a robot something), grants that
  // time with the counts of what each process must have received, waits for
  // every living process's report and for the requests and events it
  // counted, and applies those in the order of their processes.
  WorldReport RunVirtual(const std::atomic<bool>& stop);

  // Clock, status and poses at their wall periods, while rounds go on.
  void Serve(int64_t& last_clock, int64_t& last_status, int64_t& last_pose);

  // A process takes part in the rounds while one of its robots lives.
  bool Living(int host) const;

  void Grant();

  // Every living process has reported this round, and its requests and
  // events of it are in.
  void CountRound();
  bool RoundDone() const;

  void TakeReports();

  // The round's rule events, then its latch requests, each in the order of
  // their processes (and, within one, as it wrote them): the same whatever
  // order the bus brought them in.
  void ApplyRound();

  // Virtual time: the rule events taken as the run ends (none normally: a
  // round's are applied at its end).
  void ApplyLateEvents();

  // The earliest time a living process has something due: its own next
  // event, or a link message another sent it in this round (one sent
  // earlier is its receiver's next event since).
  int64_t ProcessesNext() const;

  // The environment's next event or the next latch deadline (simulated).
  int64_t NextWorldEvent() const {
    return std::min({ToNs(env_->next_time()), deadlines_.empty() ? INT64_MAX : deadlines_.top().first,
                     NextIntervention()});
  }
  // The schedule's next intervention (simulated), INT64_MAX once all happened.
  int64_t NextIntervention() const {
    return next_intervention_ < c_.interventions.size() ? ToNs(c_.interventions[next_intervention_].at_s) : INT64_MAX;
  }
  // The schedule's next intervention, at its time (world_interventions.cc).
  void Intervene();
  // A live one in a run control: parsed, and carried out now (real time)
  // or between rounds (virtual time, CarryLive).
  void OnLiveIntervention(const flotilla_dds_RunControl& s);
  void CarryLive();
  // Intervention `index` now: recorded, published, a kill's processes given up.
  void Carry(int index, const agent::Intervention& x, const std::string& wire);
  // On flotilla_intervention, for observers and (live ones) the agents.
  void PublishIntervention(int index, const std::string& wire);
  // Every robot of the process that hosts `robot` given up, for good (no
  // lease regained brings it back; a process started again does).
  void KillProcessOf(int robot, int64_t now);
  // Steps the earlier of the two, at its time.
  void StepWorldEvent(std::vector<Touch>& touches);
  int64_t Now(int64_t wall) const { return c_.virtual_time ? sim_ : clock_.At(wall); }
  int TargetYield() const;

  bool Discovered();

  // What discovery still waits for, for the log.
  std::string DiscoveryProgress() const;

  void OpenContact(const Touch& t);

  void ReleaseLatch(uint64_t id, bool unlink);

  // A bond released without an unlink rule: into the history, and onto the
  // bus for observers (a RuleEvent of kind 4 from the world), so that a
  // recording holds it too.
  void BondLost(int a, int sa, int b, int sb);

  // A robot given up, or back fresh in a process started again: for the
  // recordings (the world's own history has it from recorder_).
  void RobotEvent(int robot, uint8_t kind, int64_t sim_ns);

  void SendLatch(int robot, int slot, int peer, int peer_slot, uint64_t id, uint8_t state);

  bool ValidRobot(uint32_t r) const { return r < static_cast<uint32_t>(c_.modules); }
  int HostOf(uint32_t robot) const { return static_cast<int>(robot) / c_.robots_per_host; }

  // Whether a sample about `robot` comes from the participant bound to the
  // process that hosts it; otherwise it is counted under `topic`.
  bool FromRobotsHost(bus::Senders& senders, const dds_sample_info_t& info, uint32_t robot, const char* topic);

  // A robot status binds its process's index to the participant that wrote
  // it, the first time, before the clock runs; a second participant that
  // claims the same process is a conflict then, and refused afterwards.
  bool BindStatus(const flotilla_dds_RobotStatus& s, const dds_sample_info_t& info);

  // The run description of another run on this domain (its world, or a
  // replay published there): before the clock runs, a conflict.
  void TakeRunInfo();

  // Latch requests: applied as they come in real time; in virtual time
  // counted and kept for the end of the round.
  void TakeRequests();

  void ApplyRequest(const flotilla_dds_LatchRequest& q);

  // Link messages a robot sent before its own writer to the peer's process
  // was matched (or every one, under hub discovery): forwarded on the peer's
  // partition. This runs on Cyclone's receive thread and touches only what
  // never changes after Init; the receiver drops what its latch no longer
  // carries, as it does for direct messages.
  static void OnRelayData(dds_entity_t reader, void* arg);

  // On the relay listener's thread: a link message is forwarded only from
  // the process that hosts its sender, once the processes are bound, and
  // only between robots and connectors of the swarm; the receiver checks
  // the rest.
  bool RelayAllowed(const flotilla_dds_LinkMessage& m, const dds_sample_info_t& info);

  // A robot's half of a rule, or its reset: from its process, in order, and
  // with labels and connectors the ruleset can produce.
  bool EventHolds(const flotilla_dds_RuleEvent& e);

  void TakeEvents();

  void ApplyEvent(const flotilla_dds_RuleEvent& e);

  // Robots' statuses: seen, counted, back, or gone.
  void TakeStatus();
  void OnStatus(int robot, const flotilla_dds_RobotStatus& s, const dds_sample_info_t& info);
  bool DisposedByItsProcess(int robot, const dds_sample_info_t& info);
  void RecheckDisposed();
  void OnGone(int robot);
  // A robot given up at simulated time `now`: its latches released, its
  // peers told.
  void GiveUp(int robot, int64_t now);

  void TakeControl();

  // Pause, resume and a new factor start a new segment of the clock where
  // it stands now; the next clock sample (written at once) tells every robot.
  void OnCommand(const flotilla_dds_RunControl& s);

  void Track();

  // Every robot of process `host` given up for dead: its slot may be taken
  // by the process started again.
  bool AllGivenUp(int host) const;

  // Who hosts each process, for agents and monitors (before the first
  // running clock sample, so that it is there before any link message).
  void PublishRoster();

  void PublishRunInfo();

  void PublishClock(uint8_t state, uint8_t reason);
  void CountHops(int robot, const flotilla_dds_RobotStatus& s);

  void PublishWorldStatus(uint8_t state, uint8_t reason);

  // Spatial worlds: every body's pose, for monitors (best effort), in
  // blocks of robots.
  void PublishPoses();

  WorldReport Finish(WorldEnd end);

  const WorldConfig c_;
  bus::Participant pp_;
  std::unique_ptr<Environment> env_;
  LatchTable table_;
  RunRecorder recorder_;
  const int hosts_;
  std::vector<Pose> poses_;
  bool lag_warned_ = false;
  bus::Entity clock_w_, info_w_, loss_w_, wstatus_w_, pose_w_, status_r_, control_r_, request_r_, event_r_, ws_;
  bus::Entity relay_r_, info_r_, roster_w_, intervention_w_;
  std::atomic<uint64_t> relayed_{0};  // counted by the relay listener
  std::vector<bus::Entity> latch_w_, relay_w_;  // by partition (host / c_.mailbox_group)
  std::vector<char> seen_;
  std::vector<char> killed_;  // robots the schedule killed (back only in a process started again)
  size_t next_intervention_ = 0;
  std::vector<agent::Intervention> live_;       // carried out, after the schedule's
  std::vector<LiveIntervention> pending_live_;  // taken, not yet carried out (virtual time)
  // Robots whose instance was disposed while their writer was matched:
  // by another process, or the robot's own not yet unmatched.
  std::map<int, dds_instance_handle_t> disposed_while_live_;
  // The link's hops as each robot's newest status counts them, and their sums.
  struct HopCount {
    uint32_t hops = 0, late = 0;
  };
  std::vector<HopCount> hop_counts_;
  uint64_t hops_ = 0, late_hops_ = 0;
  int discovered_ = 0;
  uint64_t loss_seq_ = 0;
  bool running_ = false, stop_requested_ = false, paused_ = false, clock_changed_ = false;
  int64_t epoch_ = 0, sim_ = 0;
  double factor_ = c_.real_time_factor;  // the run's factor now (a monitor may change it)
  const int64_t pose_period_ns_ = static_cast<int64_t>(1e9 / std::clamp(c_.pose_rate_hz, 0.1, 1000.0));
  agent::ClockSegment clock_;            // simulated time as a function of wall time
  const std::pair<uint64_t, uint64_t> boot_ = bus::BootId();
  std::priority_queue<std::pair<int64_t, uint64_t>, std::vector<std::pair<int64_t, uint64_t>>, std::greater<>>
      deadlines_;
  WorldReport r_;
  // Who may say what: the swarm's limits, this participant, the participant
  // of each process (bound before the clock runs; read by the relay
  // listener once bound_), each reader's senders, the run controls' key.
  const agent::SampleLimits limits_;
  const dds_guid_t self_;
  std::vector<std::optional<dds_guid_t>> host_pp_;
  mutable std::mutex host_pp_mu_;  // the relay listener reads host_pp_; a restart writes it
  std::atomic<bool> bound_{false};
  bus::Senders status_s_, control_s_, request_s_, event_s_, relay_s_, info_s_;
  std::vector<agent::SeqWindow> event_seq_;  // by process
  std::optional<bus::ControlVerifier> control_;
  bus::Rejections rejected_{"the world"};
  bool foreign_warned_ = false;
  std::set<std::array<uint8_t, 16>> ready_observers_;  // participants of monitors that hear every process
  int64_t robots_seen_at_ = 0;                          // wall: every robot's status seen
  bool observers_warned_ = false;
  // Virtual time: the rounds (RunVirtual).
  struct VirtualTime {
    struct HostRound {
      uint64_t round = 0;  // its last report's
      int64_t next_ns = INT64_MAX, sent_ns = INT64_MAX;
      uint64_t requests = 0, events = 0;  // sent in all, as it counts them
      std::vector<uint64_t> links_to;     // link messages it sent to each process, in all
      // What the last grant it took part in said it must have received, and
      // whether it takes part in this one.
      uint64_t granted_links = UINT64_MAX, granted_latches = UINT64_MAX;
      bool involved = false;
      // Killed by the schedule since the last grant: it takes the next one
      // (and dies at it, as its plan says) though the world waits no more.
      bool doomed = false;
    };
    uint64_t round = 0;
    std::vector<HostRound> hosts;
    std::vector<uint64_t> links_to, latches_to;     // what each process must have received
    uint64_t latches_written = 0;
    uint32_t live_written = 0;  // live interventions written (every process takes them before a round)
    int64_t last_grant_ns = -1;  // the time of the last round granted
    uint64_t delivered = 0;  // link messages and latch states granted, in all
    std::vector<uint64_t> requests_in, events_in;   // what each process's arrived
    std::vector<flotilla_dds_LatchRequest> requests;  // this round's, to apply at its end
    std::vector<flotilla_dds_RuleEvent> events;
  } vt_;
  std::vector<bus::Entity> grant_w_;  // by partition (host / c_.mailbox_group)
  bus::Entity report_r_;
  bus::Senders report_s_;
};

}  // namespace flotilla::world::host
