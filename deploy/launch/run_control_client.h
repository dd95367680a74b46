// `flotilla ctl`'s hand on a running swarm: the run's controls (pause,
// resume, stop, a new factor, a live intervention), signed with its control
// key, and what the world says back (its status; the interventions it
// carried out). A DDS adapter.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flotilla.h"
#include "idl/bus.h"
#include "idl/control_auth.h"
#include "idl/sender.h"
#include "synth/status.h"

namespace flotilla::deploy {

class RunControlClient {
 public:
  // `security`: a secure run's monitor credentials.
  static StatusOr<RunControlClient> Open(uint32_t domain, uint32_t run_id, const bus::ControlKey& key,
                                         const std::optional<bus::SecurityFiles>& security = std::nullopt);
  // Until the run's world is heard (its status) and reads this client's
  // controls, for at most `wait_s` of wall time.
  Status WaitForWorld(double wait_s);
  // Signs and writes a control: `command` (bus::Command), a factor
  // (kSetFactor), an Intervention's bytes (kIntervene).
  Status Send(uint8_t command, double factor = 0, const std::string& intervention = {});
  // The newest world status since the last poll, if any came.
  std::optional<flotilla_dds_WorldStatus> Poll();
  // The interventions the world wrote since the last call: index, time and
  // bytes (an AppliedIntervention without its time).
  struct Heard {
    uint32_t index;
    int64_t sim_time_ns;
    std::string bytes;
  };
  std::vector<Heard> TakeInterventions();

 private:
  RunControlClient(bus::Participant pp, uint32_t run_id, const bus::ControlKey& key)
      : pp_(std::move(pp)), run_id_(run_id), key_(key) {}
  bool FromWorld(bus::Senders& senders, const dds_sample_info_t& info);
  bus::Participant pp_;
  uint32_t run_id_;
  bus::ControlKey key_;
  bus::Entity status_r_, intervention_r_, control_w_;
  bus::Senders status_s_, intervention_s_;
  std::optional<dds_guid_t> world_;  // the first participant that writes this run's status as its world
};

}  // namespace flotilla::deploy
