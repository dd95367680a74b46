#include "deploy/launch/run_observer.h"

#include <algorithm>

namespace flotilla::deploy {

StatusOr<RunObserver> RunObserver::Open(uint32_t domain, uint32_t run_id, const bus::ControlKey& key,
                                        const std::optional<bus::SecurityFiles>& security) {
  auto pp = bus::Participant::Create(domain, {1.0, {bus::Role::kLauncher, run_id, -1}, security});
  if (!pp.ok()) return pp.status();
  RunObserver o(std::move(pp).value(), run_id, key);
  auto r = o.pp_.Reader(bus::Topic::kWorldStatus, {});
  if (!r.ok()) return r.status();
  auto w = o.pp_.Writer(bus::Topic::kRunControl, {});
  if (!w.ok()) return w.status();
  auto pr = o.pp_.Reader(bus::Topic::kPose, {});
  if (!pr.ok()) return pr.status();
  o.status_r_ = std::move(r).value();
  o.control_w_ = std::move(w).value();
  o.pose_r_ = std::move(pr).value();
  o.status_s_ = bus::Senders(o.status_r_.get());
  o.pose_s_ = bus::Senders(o.pose_r_.get());
  return o;
}

std::optional<flotilla_dds_WorldStatus> RunObserver::Poll() {
  std::optional<flotilla_dds_WorldStatus> last;
  bus::TakeAll<flotilla_dds_WorldStatus>(status_r_.get(), [&](const flotilla_dds_WorldStatus& s,
                                                              const dds_sample_info_t& info) {
    if (!info.valid_data || s.run_id != run_id_) return;
    const bus::Sender* from = status_s_.Of(info.publication_handle);
    if (!from || from->id.role != bus::Role::kWorld || from->id.run_id != run_id_) return;
    if (!world_) world_ = from->participant;
    if (bus::SameParticipant(*world_, from->participant)) last = s;
  });
  bus::TakeAll<flotilla_dds_PoseBlock>(pose_r_.get(), [&](const flotilla_dds_PoseBlock& b,
                                                          const dds_sample_info_t& info) {
    if (!info.valid_data || !world_) return;
    const bus::Sender* from = pose_s_.Of(info.publication_handle);
    if (!from || !bus::SameParticipant(*world_, from->participant)) return;
    for (uint32_t k = 0; k < std::min<uint32_t>(b.count, bus::kPoseBlock); ++k) {
      ++pose_samples_;
      pose_robots_.insert(b.first_robot + k);
    }
  });
  return last;
}

void RunObserver::Stop() {
  flotilla_dds_RunControl c{};
  c.run_id = run_id_;
  c.command = bus::kStop;
  c.reason = 3;
  bus::SignControl(key_, pp_.guid(), c);
  dds_write(control_w_.get(), &c);
}

}  // namespace flotilla::deploy
