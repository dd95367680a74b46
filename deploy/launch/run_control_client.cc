#include "deploy/launch/run_control_client.h"

#include <chrono>
#include <thread>

#include "idl/host_clock.h"

namespace flotilla::deploy {

StatusOr<RunControlClient> RunControlClient::Open(uint32_t domain, uint32_t run_id, const bus::ControlKey& key,
                                                  const std::optional<bus::SecurityFiles>& security) {
  auto pp = bus::Participant::Create(domain, {1.0, {bus::Role::kMonitor, run_id, -1}, security});
  if (!pp.ok()) return pp.status();
  RunControlClient c(std::move(pp).value(), run_id, key);
  auto r = c.pp_.ObserverReader(bus::Topic::kWorldStatus, {});
  if (!r.ok()) return r.status();
  auto i = c.pp_.Reader(bus::Topic::kIntervention, {});
  if (!i.ok()) return i.status();
  auto w = c.pp_.Writer(bus::Topic::kRunControl, {});
  if (!w.ok()) return w.status();
  c.status_r_ = std::move(r).value();
  c.intervention_r_ = std::move(i).value();
  c.control_w_ = std::move(w).value();
  c.status_s_ = bus::Senders(c.status_r_.get());
  c.intervention_s_ = bus::Senders(c.intervention_r_.get());
  return c;
}

bool RunControlClient::FromWorld(bus::Senders& senders, const dds_sample_info_t& info) {
  const bus::Sender* from = senders.Of(info.publication_handle);
  if (!from || from->id.role != bus::Role::kWorld || from->id.run_id != run_id_) return false;
  if (!world_) world_ = from->participant;
  return bus::SameParticipant(*world_, from->participant);
}

Status RunControlClient::WaitForWorld(double wait_s) {
  const int64_t deadline = bus::MonotonicNs() + static_cast<int64_t>(wait_s * 1e9);
  bool heard = false;
  while (bus::MonotonicNs() < deadline) {
    heard = heard || Poll().has_value();
    // The world's reader of controls matched, and acknowledging: what is
    // written now reaches it.
    if (heard && bus::MatchedReaders(control_w_.get()) > 0) return Status::Ok();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return Status::Unavailable(heard ? "the run's world does not read its controls"
                                   : "no world of run " + std::to_string(run_id_) + " answers (has the run ended?)");
}

Status RunControlClient::Send(uint8_t command, double factor, const std::string& intervention) {
  flotilla_dds_RunControl c{};
  c.run_id = run_id_;
  c.command = command;
  c.real_time_factor = factor;
  c.intervention._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(intervention.data()));
  c.intervention._length = c.intervention._maximum = static_cast<uint32_t>(intervention.size());
  c.intervention._release = false;
  bus::SignControl(key_, pp_.guid(), c);
  if (const dds_return_t rc = dds_write(control_w_.get(), &c); rc != DDS_RETCODE_OK) {
    return Status::Unavailable(std::string("cannot write the run control: ") + dds_strretcode(rc));
  }
  // Reliable: once acknowledged, the world has it.
  if (dds_wait_for_acks(control_w_.get(), DDS_SECS(5)) != DDS_RETCODE_OK) {
    return Status::Unavailable("the world did not acknowledge the run control within 5 s");
  }
  return Status::Ok();
}

std::optional<flotilla_dds_WorldStatus> RunControlClient::Poll() {
  std::optional<flotilla_dds_WorldStatus> last;
  bus::TakeAll<flotilla_dds_WorldStatus>(status_r_.get(), [&](const flotilla_dds_WorldStatus& s,
                                                              const dds_sample_info_t& info) {
    if (info.valid_data && s.run_id == run_id_ && FromWorld(status_s_, info)) last = s;
  });
  return last;
}

std::vector<RunControlClient::Heard> RunControlClient::TakeInterventions() {
  std::vector<Heard> out;
  bus::TakeLoaned<flotilla_dds_InterventionEvent>(intervention_r_.get(), [&](const flotilla_dds_InterventionEvent& e,
                                                                             const dds_sample_info_t& info) {
    if (!info.valid_data || e.run_id != run_id_ || !FromWorld(intervention_s_, info)) return;
    out.push_back({e.index, e.sim_time_ns,
                   std::string(reinterpret_cast<const char*>(e.intervention._buffer), e.intervention._length)});
  });
  return out;
}

}  // namespace flotilla::deploy
