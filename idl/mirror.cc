#include "idl/mirror.h"

#include <algorithm>

#include "idl/bus.h"

namespace flotilla::bus {

void ToProto(const flotilla_dds_RobotStatus& s, pb::RobotStatus* out) {
  out->set_robot_id(s.robot_id);
  out->set_label_a(s.label_a);
  out->set_label_n(s.label_n);
  out->set_latched_mask(s.latched_mask);
  out->set_bonded_mask(s.bonded_mask);
  out->set_connectors(s.connectors);
  out->set_sim_time_ns(s.sim_time_ns);
  out->set_seq(s.seq);
  out->set_busy(s.busy);
  out->set_committed(s.committed);
  out->set_aborted(s.aborted);
  out->set_bus_hop_us(s.bus_hop_us);
  out->set_hops(s.hops);
  out->set_late_hops(s.late_hops);
  for (int k = 0; k < kMaxConnectors; ++k) {
    if (s.peer[k] == kNoRobot) continue;
    pb::Peer* p = out->add_peer();
    p->set_slot(static_cast<uint32_t>(k + 1));
    p->set_robot(s.peer[k]);
    p->set_peer_slot(s.peer_slot[k]);
  }
}

void FromProto(const pb::RobotStatus& p, flotilla_dds_RobotStatus* out) {
  out->robot_id = p.robot_id();
  out->label_a = p.label_a();
  out->label_n = static_cast<uint8_t>(p.label_n());
  out->latched_mask = static_cast<uint8_t>(p.latched_mask());
  out->bonded_mask = static_cast<uint8_t>(p.bonded_mask());
  out->connectors = static_cast<uint16_t>(p.connectors());
  out->sim_time_ns = p.sim_time_ns();
  out->seq = p.seq();
  out->busy = p.busy();
  out->committed = p.committed();
  out->aborted = p.aborted();
  out->bus_hop_us = p.bus_hop_us();
  out->hops = p.hops();
  out->late_hops = p.late_hops();
  std::fill(std::begin(out->peer), std::end(out->peer), kNoRobot);
  for (const pb::Peer& q : p.peer()) {
    if (q.slot() < 1 || q.slot() > static_cast<uint32_t>(kMaxConnectors)) continue;
    out->peer[q.slot() - 1] = q.robot();
    out->peer_slot[q.slot() - 1] = static_cast<uint8_t>(q.peer_slot());
  }
}

void ToProto(const flotilla_dds_RuleEvent& s, pb::RuleEvent* out) {
  out->set_robot(s.robot);
  out->set_txn(s.txn);
  out->set_kind(s.kind);
  out->set_rule(s.rule);
  out->set_swapped(s.swapped);
  out->set_coordinator(s.coordinator);
  out->set_slot(s.slot);
  out->set_peer(s.peer);
  out->set_before_a(s.before_a);
  out->set_before_n(s.before_n);
  out->set_after_a(s.after_a);
  out->set_after_n(s.after_n);
  out->set_sim_time_ns(s.sim_time_ns);
  out->set_seq(s.seq);
}

void FromProto(const pb::RuleEvent& p, flotilla_dds_RuleEvent* out) {
  out->robot = p.robot();
  out->txn = p.txn();
  out->kind = static_cast<uint8_t>(p.kind());
  out->rule = p.rule();
  out->swapped = p.swapped();
  out->coordinator = p.coordinator();
  out->slot = static_cast<uint8_t>(p.slot());
  out->peer = p.peer();
  out->before_a = p.before_a();
  out->before_n = static_cast<uint16_t>(p.before_n());
  out->after_a = p.after_a();
  out->after_n = static_cast<uint16_t>(p.after_n());
  out->sim_time_ns = p.sim_time_ns();
  out->seq = p.seq();
}

void ToProto(const flotilla_dds_PoseBlock& s, pb::PoseBlock* out) {
  out->set_first_robot(s.first_robot);
  out->set_sim_time_ns(s.sim_time_ns);
  out->set_wall_ns(s.wall_ns);
  const int n = std::min<int>(s.count, kPoseBlock);
  for (int k = 0; k < n; ++k) {
    out->add_x_m(s.x_m[k]);
    out->add_y_m(s.y_m[k]);
    out->add_yaw_rad(s.yaw_rad[k]);
  }
}

void FromProto(const pb::PoseBlock& p, flotilla_dds_PoseBlock* out) {
  out->first_robot = p.first_robot();
  out->count = static_cast<uint16_t>(std::min({p.x_m_size(), p.y_m_size(), p.yaw_rad_size(), kPoseBlock}));
  out->sim_time_ns = p.sim_time_ns();
  out->wall_ns = p.wall_ns();
  for (int k = 0; k < out->count; ++k) {
    out->x_m[k] = p.x_m(k);
    out->y_m[k] = p.y_m(k);
    out->yaw_rad[k] = p.yaw_rad(k);
  }
}

void ToProto(const flotilla_dds_WorldStatus& s, pb::WorldStatus* out) {
  out->set_run_id(s.run_id);
  out->set_sim_time_ns(s.sim_time_ns);
  out->set_state(s.state);
  out->set_reason(s.reason);
  out->set_real_time_factor(s.real_time_factor);
  out->set_robots_expected(s.robots_expected);
  out->set_robots_discovered(s.robots_discovered);
  out->set_robots_alive(s.robots_alive);
  out->set_yield(s.yield);
  out->set_max_yield(s.max_yield);
  out->set_encounters(s.encounters);
  out->set_contacts(s.contacts);
  out->set_links(s.links);
  out->set_unlinks(s.unlinks);
  out->set_wrong_structures(s.wrong_structures);
  out->set_bonds_lost(s.bonds_lost);
  out->set_timeout_releases(s.timeout_releases);
  out->set_stale_firings(s.stale_firings);
  out->set_label_resets(s.label_resets);
  out->set_halves(s.halves);
  out->set_hops(s.hops);
  out->set_late_hops(s.late_hops);
}

void FromProto(const pb::WorldStatus& p, flotilla_dds_WorldStatus* out) {
  out->run_id = p.run_id();
  out->sim_time_ns = p.sim_time_ns();
  out->state = static_cast<uint8_t>(p.state());
  out->reason = static_cast<uint8_t>(p.reason());
  out->real_time_factor = p.real_time_factor();
  out->robots_expected = p.robots_expected();
  out->robots_discovered = p.robots_discovered();
  out->robots_alive = p.robots_alive();
  out->yield = p.yield();
  out->max_yield = p.max_yield();
  out->encounters = p.encounters();
  out->contacts = p.contacts();
  out->links = p.links();
  out->unlinks = p.unlinks();
  out->wrong_structures = p.wrong_structures();
  out->bonds_lost = p.bonds_lost();
  out->timeout_releases = p.timeout_releases();
  out->stale_firings = p.stale_firings();
  out->label_resets = p.label_resets();
  out->halves = p.halves();
  out->hops = p.hops();
  out->late_hops = p.late_hops();
}

void ToProto(const flotilla_dds_Clock& s, pb::Clock* out) {
  out->set_run_id(s.run_id);
  out->set_sim_time_ns(s.sim_time_ns);
  out->set_real_time_factor(s.real_time_factor);
  out->set_anchor_wall_ns(s.anchor_wall_ns);
  out->set_anchor_sim_ns(s.anchor_sim_ns);
  out->set_boot_id_hi(s.boot_id_hi);
  out->set_boot_id_lo(s.boot_id_lo);
  out->set_state(s.state);
  out->set_reason(s.reason);
  out->set_robots_alive(s.robots_alive);
}

void FromProto(const pb::Clock& p, flotilla_dds_Clock* out) {
  out->run_id = p.run_id();
  out->sim_time_ns = p.sim_time_ns();
  out->real_time_factor = p.real_time_factor();
  out->anchor_wall_ns = p.anchor_wall_ns();
  out->anchor_sim_ns = p.anchor_sim_ns();
  out->boot_id_hi = p.boot_id_hi();
  out->boot_id_lo = p.boot_id_lo();
  out->state = static_cast<uint8_t>(p.state());
  out->reason = static_cast<uint8_t>(p.reason());
  out->robots_alive = p.robots_alive();
}

void ToProto(const flotilla_dds_LatchState& s, pb::LatchState* out) {
  out->set_robot(s.robot);
  out->set_slot(s.slot);
  out->set_peer(s.peer);
  out->set_peer_slot(s.peer_slot);
  out->set_contact(s.contact);
  out->set_state(s.state);
  out->set_sim_time_ns(s.sim_time_ns);
}

void FromProto(const pb::LatchState& p, flotilla_dds_LatchState* out) {
  out->robot = p.robot();
  out->slot = static_cast<uint8_t>(p.slot());
  out->peer = p.peer();
  out->peer_slot = static_cast<uint8_t>(p.peer_slot());
  out->contact = p.contact();
  out->state = static_cast<uint8_t>(p.state());
  out->sim_time_ns = p.sim_time_ns();
}

void ToProto(const flotilla_dds_LinkMessage& s, pb::LinkMessage* out) {
  out->set_dst(s.dst);
  out->set_dst_slot(s.dst_slot);
  out->set_src(s.src);
  out->set_src_slot(s.src_slot);
  out->set_contact(s.contact);
  out->set_deliver_ns(s.deliver_ns);
  out->set_sent_wall_ns(s.sent_wall_ns);
  out->set_delay_ns(s.delay_ns);
  out->set_seq(s.seq);
  out->set_type(s.type);
  out->set_kind(s.kind);
  out->set_txn(s.txn);
  out->set_label_a(s.label_a);
  out->set_label_h(s.label_h);
  out->set_rule(s.rule);
  out->set_swapped(s.swapped);
  out->set_reason(s.reason);
  out->set_round(s.round);
  out->set_lock(s.lock);
}

void FromProto(const pb::LinkMessage& p, flotilla_dds_LinkMessage* out) {
  out->dst = p.dst();
  out->dst_slot = static_cast<uint8_t>(p.dst_slot());
  out->src = p.src();
  out->src_slot = static_cast<uint8_t>(p.src_slot());
  out->contact = p.contact();
  out->deliver_ns = p.deliver_ns();
  out->sent_wall_ns = p.sent_wall_ns();
  out->delay_ns = p.delay_ns();
  out->seq = p.seq();
  out->type = static_cast<uint8_t>(p.type());
  out->kind = static_cast<uint8_t>(p.kind());
  out->txn = p.txn();
  out->label_a = p.label_a();
  out->label_h = static_cast<uint16_t>(p.label_h());
  out->rule = p.rule();
  out->swapped = p.swapped();
  out->reason = static_cast<uint8_t>(p.reason());
  out->round = p.round();
  out->lock = p.lock();
}

}  // namespace flotilla::bus
