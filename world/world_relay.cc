#include "world/world_host_core.h"

namespace flotilla::world::host {

void Host::OnRelayData(dds_entity_t reader, void* arg) {
  Host* h = static_cast<Host*>(arg);
  bus::TakeAll<flotilla_dds_LinkMessage>(reader, [&](const flotilla_dds_LinkMessage& m,
                                                     const dds_sample_info_t& info) {
    if (!info.valid_data || !h->RelayAllowed(m, info)) return;
    h->relayed_.fetch_add(1, std::memory_order_relaxed);
    const int host = static_cast<int>(m.dst) / h->c_.robots_per_host;
    const dds_return_t rc = dds_write(h->relay_w_[host / h->c_.mailbox_group].get(), &m);
    if (rc != DDS_RETCODE_OK) spdlog::warn("cannot relay a link message: {}", dds_strretcode(rc));
  });
}

bool Host::RelayAllowed(const flotilla_dds_LinkMessage& m, const dds_sample_info_t& info) {
  if (!bound_.load(std::memory_order_acquire)) {
    rejected_.Count("link (relay)", "before the clock runs");
    return false;
  }
  if (const char* why = agent::RelayProblem(limits_, m)) {
    rejected_.Count("link (relay)", why);
    return false;
  }
  const bus::Sender* from = relay_s_.Of(info.publication_handle);
  std::optional<dds_guid_t> bound;
  {
    std::lock_guard<std::mutex> lock(host_pp_mu_);  // a restart rebinds it on the main thread
    bound = host_pp_[HostOf(m.src)];
  }
  if (!from || !bound || !bus::SameParticipant(from->participant, *bound)) {
    rejected_.Count("link (relay)", "not from the process that hosts the sender");
    return false;
  }
  return true;
}

}  // namespace flotilla::world::host
