#include "agent/robot_host_core.h"

namespace flotilla::agent::host {

bool Host::TakeGrants() {
  struct Grant {
    uint64_t round;
    int64_t time_ns;
    uint64_t links, latches;
    uint32_t interventions;
  };
  std::vector<Grant> got;
  bus::TakeLoaned<flotilla_dds_TimeGrant>(grant_r_.get(), [&](const flotilla_dds_TimeGrant& g,
                                                          const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    if (g.run_id != c_.run_id || !FromWorld(grant_s_.Of(info.publication_handle))) {
      rejected_.Count("time grant", "not from this run's world");
      return;
    }
    if (const char* why = TimeGrantProblem(hosts_, g)) {
      rejected_.Count("time grant", why);
      return;
    }
    const uint64_t last = got.empty() ? vt_round_ : got.back().round;
    if (g.round <= last) {
      rejected_.Count("time grant", "an old round");
      return;
    }
    got.push_back({g.round, g.time_ns, g.links_to._buffer[c_.host], g.latches_to._buffer[c_.host], g.interventions});
  });
  for (const Grant& g : got) {
    running_ = true;
    // The live interventions before this round first: one may kill this
    // process, or change a link the round sends over.
    if (!WaitForInterventions(g.interventions, WallNs() + kRoundWaitNs)) return false;
    // The schedule (or a live intervention) kills this process at this
    // time: before it handles anything due then, as the world gave its
    // robots up first.
    if (g.time_ns >= kill_ns_) Die(g.time_ns);
    // Nothing new to receive and nothing due by then: this process sits
    // the round out, as the world decides from the same grant.
    if (g.links == granted_links_ && g.latches == granted_latches_ && NextDue() > g.time_ns) continue;
    granted_links_ = g.links;
    granted_latches_ = g.latches;
    if (!RunRound(g.round, g.time_ns, g.links, g.latches)) return false;
  }
  return true;
}

bool Host::RunRound(uint64_t round, int64_t time_ns, uint64_t want_links, uint64_t want_latches) {
  const int64_t deadline = WallNs() + kRoundWaitNs;
  for (;;) {
    TakeRoundInputs();
    // Before the first report, the world's readers of what this process
    // writes are matched on this side too: a reliable writer sends
    // nothing to a reader it has not matched yet, and a round would wait
    // for it for ever.
    if (!writers_matched_) writers_matched_ = WritersMatched() && bus::MatchedReaders(report_w_.get()) > 0;
    if (writers_matched_ && links_in_ >= want_links && latches_in_ >= want_latches) break;
    if (WallNs() > deadline) {
      spdlog::error("virtual time: round {} still waits for {} link messages and {} latch states after {:.0f} s",
                    round, want_links > links_in_ ? want_links - links_in_ : 0,
                    want_latches > latches_in_ ? want_latches - latches_in_ : 0, ToS(kRoundWaitNs));
      return false;
    }
    dds_waitset_wait(round_ws_.get(), nullptr, 0, writers_matched_ ? kIdleWaitNs : kPollNs);
  }
  vt_round_ = round;
  vt_now_ = std::max(vt_now_, time_ns);
  for (const flotilla_dds_LatchState& s : pending_latches_) OnLatchState(s);
  pending_latches_.clear();
  size_t kept = 0;
  for (const flotilla_dds_LinkMessage& m : arrived_) {
    if (m.round < round) {
      OnLink(m);
    } else {
      arrived_[kept++] = m;  // sent in this round, as this process ran it: the next one's
    }
  }
  arrived_.resize(kept);
  round_sent_ns_ = INT64_MAX;
  ProcessDue();
  flotilla_dds_TimeReport r{};
  r.run_id = c_.run_id;
  r.host = static_cast<uint32_t>(c_.host);
  r.round = round;
  r.next_ns = NextDue() == INT64_MAX ? INT64_MAX : std::max(NextDue(), vt_now_);
  r.sent_ns = round_sent_ns_;
  r.requests = requests_out_;
  r.events = events_out_;
  r.links_to._buffer = links_to_.data();
  r.links_to._length = r.links_to._maximum = static_cast<uint32_t>(links_to_.size());
  r.links_to._release = false;
  return Write(report_w_.get(), &r, "time report");
}

void Host::TakeRoundInputs() {
  bus::TakeAll<flotilla_dds_LatchState>(latch_r_.get(), [&](const flotilla_dds_LatchState& s,
                                                           const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    // Counted as the world counted them: those for this process's robots.
    if (FromWorld(latch_s_.Of(info.publication_handle)) && !ForNeighbour(s.robot)) ++latches_in_;
    if (LatchHolds(s, info)) pending_latches_.push_back(s);
  });
  bus::TakeAll<flotilla_dds_LinkMessage>(link_r_.get(), [&](const flotilla_dds_LinkMessage& s,
                                                           const dds_sample_info_t& info) {
    if (!info.valid_data || s.type == kProbe) return;
    const bus::Sender* from = link_s_.Of(info.publication_handle);
    if (from && (FromWorld(from) || (from->id.role == bus::Role::kAgent && from->id.run_id == c_.run_id)) &&
        !ForNeighbour(s.dst)) {
      ++links_in_;
    }
    if (LinkHolds(s, info)) arrived_.push_back(s);
  });
}

}  // namespace flotilla::agent::host
