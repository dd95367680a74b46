#include "agent/robot_host_core.h"

namespace flotilla::agent::host {

void Host::OnBusData(dds_entity_t, void* arg) {
  Host* h = static_cast<Host*>(arg);
  // A write to a robot of this same process is delivered in the writing
  // thread, which holds the lock: it pumps the reader itself when done.
  if (h->owner_.load() == std::this_thread::get_id()) return;
  // Never wait here: Cyclone serializes this callback with local
  // deliveries, which the main thread makes while it holds the lock. If
  // the main thread is busy, it is woken to take the data itself.
  std::unique_lock<std::mutex> held(h->mu_, std::try_to_lock);
  if (!held.owns_lock()) {
    ++h->handoffs_;
    dds_set_guardcondition(h->wake_.get(), true);
    return;
  }
  HostLock lock(*h, std::move(held));
  const int64_t due = h->NextDue();
  h->TakeLatchStates();
  h->Pump();
  for (int i = 0; i < h->count_; ++i) {
    if (h->robots_[i].dirty) h->PublishStatus(i);
  }
  // A message or a timer due sooner than the main thread's wait.
  if (h->NextDue() < due) dds_set_guardcondition(h->wake_.get(), true);
}

void Host::Pump() {
  for (;;) {
    const int n = TakeLinks();
    if (running_) ProcessDue();
    if (n == 0) return;
  }
}

int64_t Host::NextDue() const {
  int64_t t = INT64_MAX;
  if (!deliveries_.empty()) t = deliveries_.top().at;
  if (!timers_.empty()) t = std::min(t, timers_.top().at);
  return t;
}

int Host::TakeLinks() {
  return bus::TakeAll<flotilla_dds_LinkMessage>(link_r_.get(),
                                         [&](const flotilla_dds_LinkMessage& s, const dds_sample_info_t& info) {
                                           if (info.valid_data && LinkHolds(s, info)) OnLink(s);
                                         });
}

bool Host::LinkHolds(const flotilla_dds_LinkMessage& s, const dds_sample_info_t& info) {
  if (s.type == kProbe) return true;  // ignored by OnLink
  const bus::Sender* from = link_s_.Of(info.publication_handle);
  if (!from) {
    rejected_.Count("link", "unknown writer");
    return false;
  }
  const bool relayed = FromWorld(from);
  if (relayed && ForNeighbour(s.dst)) return false;  // the relay's word to a process sharing the partition
  const int src_host = static_cast<int>(s.src / static_cast<uint32_t>(c_.robots_per_host));
  if (!relayed) {
    if (from->id.role != bus::Role::kAgent || from->id.run_id != c_.run_id || from->id.host != src_host ||
        !limits_.Robot(s.src)) {
      rejected_.Count("link", "not from the process that hosts the sender");
      return false;
    }
    // The roster is the world's word; until it is here, the claim.
    if (auto it = roster_.find(src_host); it != roster_.end() && !bus::SameParticipant(it->second, from->participant)) {
      rejected_.Count("link", "not from the participant the world bound to the sender's process");
      return false;
    }
  }
  if (const char* why = LinkMessageProblem(limits_, here_, s)) {
    rejected_.Count("link", why);
    return false;
  }
  const int r = static_cast<int>(s.dst) - first_;
  if (running_) {
    const int64_t now = Now();
    const int64_t behind = ToNs(std::max(60.0, 30 * clock_.rate()));
    if (s.deliver_ns > now + ToNs(kMaxAheadS) || s.deliver_ns < now - behind) {
      rejected_.Count("link", "delivery time out of the run");
      return false;
    }
  }
  const Port& p = robots_[r].ports[s.dst_slot];
  if (s.contact == p.contact && (s.src != p.peer || s.src_slot != p.peer_slot)) {
    rejected_.Count("link", "not from the robot across the contact");
    return false;
  }
  if (deliveries_.size() + early_.size() >= kMaxWaitingPerConnector * robots_.size() * limits_.connectors()) {
    rejected_.Count("link", "flood (too many waiting on one connector)");
    return false;
  }
  if (!seq_in_[src_host].Accept(s.seq)) {
    rejected_.Count("link", "repeated or too old (sequence number)");
    return false;
  }
  return true;
}

void Host::OnLink(const flotilla_dds_LinkMessage& s) {
  if (s.type == kProbe) return;
  const int r = static_cast<int>(s.dst) - first_;
  if (r < 0 || r >= count_ || s.dst_slot < 1 || s.dst_slot >= robots_[r].ports.size()) return;
  const Message m = MessageOf(s);
  const int64_t arrived = WallNs();
  const uint32_t src_host = s.src / static_cast<uint32_t>(c_.robots_per_host);
  Delivery d{s.deliver_ns, seq_++, r,       s.dst_slot, s.contact,      m, s.sent_wall_ns,
             s.delay_ns,   arrived, clock_.segment(), src_host, s.seq};
  if (s.src / static_cast<uint32_t>(c_.robots_per_host) != static_cast<uint32_t>(c_.host)) {
    last_bus_hop_us_ = static_cast<uint32_t>(std::clamp<int64_t>((arrived - s.sent_wall_ns) / 1000, 1, UINT32_MAX));
  }
  const Port& p = robots_[r].ports[s.dst_slot];
  spdlog::trace("robot {}:{} hears type {} txn {:x} from {} over contact {} (port: contact {}, seen {})", s.dst,
                s.dst_slot, s.type, s.txn, s.src, s.contact, p.contact, p.seen);
  if (s.contact > p.seen) {
    ++stats_.early;
    early_.push_back(d);
  } else if (s.contact == p.contact) {
    deliveries_.push(d);
  } else {
    ++stats_.messages_dropped;
  }
}

void Host::ProcessDue() {
  for (;;) {
    const int64_t now = Now();
    const bool d = !deliveries_.empty() && deliveries_.top().at <= now;
    const bool t = !timers_.empty() && timers_.top().at <= now;
    if (!d && !t) return;
    if (d && (!t || deliveries_.top().at <= timers_.top().at)) {
      const Delivery x = deliveries_.top();
      deliveries_.pop();
      const Port& p = robots_[x.robot].ports[x.slot];
      if (p.contact != x.contact) {
        spdlog::trace("robot {}:{} drops txn {:x}: contact {} is gone", first_ + x.robot, x.slot, x.msg.txn,
                      x.contact);
        ++stats_.messages_dropped;
        continue;
      }
      ++stats_.messages_delivered;
      // A message whose way spanned a pause or a new factor has no one
      // wall-clock delay to compare with: its latency is not sampled.
      if (c_.virtual_time || x.segment != clock_.segment() || clock_.rate() <= 0) {
        Handle(x.robot, [&](Controller& c, Effects& out) { c.OnMessage(x.slot, x.msg, out); });
        continue;
      }
      // Reservoir of latency samples (a uniform subset of all deliveries).
      const double excess = ToS(WallNs() - x.sent_wall) - ToS(x.delay_ns) / clock_.rate();
      const double error = std::abs(ToS(now - x.at));
      const double bus = ToS(x.arrived_wall - x.sent_wall);
      Robot& to = robots_[x.robot];
      ++to.hops;
      if (excess > c_.late_hop_s) {
        ++to.late_hops;
        ++stats_.late_hops;
      }
      const uint64_t k = stats_.hop_samples_seen++;
      if (stats_.hop_excess_s.size() < kMaxSamples) {
        stats_.hop_excess_s.push_back(excess);
        stats_.delay_error_s.push_back(error);
        stats_.bus_hop_s.push_back(bus);
      } else if (const uint64_t j = sample_rng_.Next() % (k + 1); j < kMaxSamples) {
        stats_.hop_excess_s[j] = excess;
        stats_.delay_error_s[j] = error;
        stats_.bus_hop_s[j] = bus;
      }
      Handle(x.robot, [&](Controller& c, Effects& out) { c.OnMessage(x.slot, x.msg, out); });
    } else {
      const TimerEv x = timers_.top();
      timers_.pop();
      Handle(x.robot, [&](Controller& c, Effects& out) { c.OnTimer(x.id, out); });
    }
  }
}

dds_entity_t Host::LinkWriter(int host) {
  if (!c_.direct_links) return relay_w_.get();
  auto it = link_w_.find(host);
  if (it == link_w_.end() && std::this_thread::get_id() != main_thread_) {
    // Cyclone's receive thread (the link listener) must not create a
    // writer: that waits on the very thread it runs in, and the process
    // hangs. The main thread opens it; this message takes the relay.
    wanted_writers_.push_back(host);
    dds_set_guardcondition(wake_.get(), true);
    return relay_w_.get();
  }
  if (it == link_w_.end()) {
    if (link_w_.size() >= kLinkWriterCache) Evict();
    auto w = pp_.Writer(bus::Topic::kLink, {bus::HostPartition(host, c_.mailbox_group)});
    if (!w.ok()) {
      spdlog::error("{}", w.status().ToString());
      return relay_w_.get();
    }
    it = link_w_.emplace(host, CachedWriter{std::move(w).value(), 0, false}).first;
    // A writer matches the readers it knows at once, but a reader drops
    // data from a writer it has not discovered yet. A probe, acknowledged,
    // shows that the peer's reader knows this writer.
    flotilla_dds_LinkMessage probe{};
    probe.dst = static_cast<uint32_t>(host * c_.robots_per_host);
    probe.type = kProbe;
    probe.sent_wall_ns = WallNs();
    Write(it->second.w.get(), &probe, "link probe");
  }
  CachedWriter& c = it->second;
  c.last_use = ++use_;
  if (!c.matched) {
    c.matched = bus::MatchedReaders(c.w.get()) > 0 && dds_wait_for_acks(c.w.get(), 0) == DDS_RETCODE_OK;
  }
  return c.matched ? c.w.get() : relay_w_.get();
}

void Host::Evict() {
  auto victim = link_w_.end();
  for (auto i = link_w_.begin(); i != link_w_.end(); ++i) {
    if (!InUse(i->first) && (victim == link_w_.end() || i->second.last_use < victim->second.last_use)) victim = i;
  }
  if (victim != link_w_.end()) link_w_.erase(victim);
}

bool Host::InUse(int host) const {
  for (const Robot& r : robots_) {
    for (const Port& p : r.ports) {
      if (p.contact != 0 && static_cast<int>(p.peer) / c_.robots_per_host == host) return true;
    }
  }
  return false;
}

}  // namespace flotilla::agent::host
