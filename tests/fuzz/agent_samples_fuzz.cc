// The samples an agent process receives (clock, latch states, link
// messages), decoded, with any field values: checked as RobotHost checks
// them (agent/sample_checks.h), and those that hold fed to the controllers
// of the process's robots as RobotHost feeds them (a latch state opens or
// releases a port; a link message over the port's current contact is a
// message; timers fire when the input says). Properties: nothing crashes,
// and a controller only ever takes labels its ruleset can produce.
#include <vector>

#include "agent/controller.h"
#include "agent/sample_checks.h"
#include "tests/fuzz/fuzz_files.h"
#include "tests/fuzz/fuzz_input.h"
#include "tests/fuzz/fuzz_swarm.h"

using namespace flotilla;

namespace {

struct Port {
  uint64_t contact = 0, seen = 0;
  uint32_t peer = 0;
  int peer_slot = 0;
};

struct Robot {
  agent::Controller c;
  std::vector<Port> ports;
  std::vector<uint64_t> timers;
};

void Take(Robot& r, agent::Effects& out) {
  for (const agent::Effects::Timer& t : out.timers) r.timers.push_back(t.id);
  out.Clear();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fuzz::FuzzSwarm& sw = fuzz::TheSwarm();
  const agent::SampleLimits limits(sw.rules, fuzz::FuzzSwarm::kModules);
  const agent::HostedRobots here{2, 2, 1, fuzz::FuzzSwarm::kRobotsPerHost};
  const uint32_t n = limits.connectors();
  std::vector<Robot> robots;
  for (int i = 0; i < here.count; ++i) {
    agent::ControllerOptions o;
    o.unlink_rate_hz = 0.01;
    robots.push_back(Robot{agent::Controller(static_cast<uint32_t>(here.first + i), sw.rules, o, 7),
                           std::vector<Port>(n + 1), {}});
  }
  fuzz::FuzzInput in(data, size);
  agent::Effects out;
  for (int step = 0; step < 4096 && !in.empty(); ++step) {
    switch (in.Below(5)) {
      case 4: {  // a virtual-time grant: counts of any length, read as the host reads them
        constexpr int kHosts = fuzz::FuzzSwarm::kModules / fuzz::FuzzSwarm::kRobotsPerHost;
        std::vector<uint64_t> links(in.Below(kHosts + 3)), latches(in.Below(kHosts + 3));
        for (uint64_t& v : links) v = in.Take<uint64_t>();
        for (uint64_t& v : latches) v = in.Take<uint64_t>();
        flotilla_dds_TimeGrant g{};
        g.round = in.Take<uint64_t>();
        g.time_ns = in.Take<int64_t>();
        g.links_to._buffer = links.data();
        g.links_to._length = g.links_to._maximum = static_cast<uint32_t>(links.size());
        g.latches_to._buffer = latches.data();
        g.latches_to._length = g.latches_to._maximum = static_cast<uint32_t>(latches.size());
        if (agent::TimeGrantProblem(kHosts, g)) break;
        FUZZ_ASSERT(g.links_to._buffer[here.host] == links[static_cast<size_t>(here.host)]);
        FUZZ_ASSERT(g.time_ns >= 0 && g.round > 0);
        break;
      }
      case 0: {
        flotilla_dds_Clock s{};
        s.run_id = in.Take<uint32_t>();
        s.sim_time_ns = in.Take<int64_t>();
        s.real_time_factor = in.Take<double>();
        s.anchor_sim_ns = in.Take<int64_t>();
        s.state = static_cast<uint8_t>(in.Near(3));
        (void)agent::ClockProblem(s);
        break;
      }
      case 1: {
        flotilla_dds_LatchState s{};
        s.robot = in.Near(fuzz::FuzzSwarm::kModules);
        s.slot = static_cast<uint8_t>(in.Near(n));
        s.peer = in.Near(fuzz::FuzzSwarm::kModules);
        s.peer_slot = static_cast<uint8_t>(in.Near(n));
        s.contact = in.Near(16);
        s.state = static_cast<uint8_t>(in.Near(3));
        if (agent::LatchStateProblem(limits, here, s)) break;
        Robot& r = robots[s.robot - static_cast<uint32_t>(here.first)];
        Port& p = r.ports[s.slot];
        p.seen = std::max(p.seen, s.contact);
        if (s.state == 1) {
          if (p.contact != 0) r.c.OnReleased(s.slot, out);
          Take(r, out);
          p = Port{s.contact, p.seen, s.peer, s.peer_slot};
          r.c.OnContact(s.slot, s.peer, s.peer_slot, out);
        } else if (s.state == 3 && p.contact == s.contact) {
          p.contact = 0;
          r.c.OnReleased(s.slot, out);
        }
        Take(r, out);
        break;
      }
      case 2: {
        flotilla_dds_LinkMessage s{};
        s.dst = in.Near(fuzz::FuzzSwarm::kModules);
        s.dst_slot = static_cast<uint8_t>(in.Near(n));
        s.src = in.Near(fuzz::FuzzSwarm::kModules);
        s.src_slot = static_cast<uint8_t>(in.Near(n));
        s.contact = in.Near(16);
        s.type = static_cast<uint8_t>(in.Near(4));
        s.kind = static_cast<uint8_t>(in.Near(2));
        s.reason = static_cast<uint8_t>(in.Near(3));
        s.txn = in.Near(16);
        s.label_a = in.Near(32);
        s.label_h = static_cast<uint16_t>(in.Near(n));
        s.rule = in.Near(static_cast<uint32_t>(sw.rules.rules().size()));
        s.swapped = in.Take<uint8_t>() & 1;
        if (agent::LinkMessageProblem(limits, here, s)) break;
        Robot& r = robots[s.dst - static_cast<uint32_t>(here.first)];
        const Port& p = r.ports[s.dst_slot];
        if (s.contact != p.contact || s.src != p.peer || static_cast<int>(s.src_slot) != p.peer_slot) break;
        r.c.OnMessage(s.dst_slot, agent::MessageOf(s), out);
        Take(r, out);
        break;
      }
      default: {
        Robot& r = robots[in.Below(static_cast<uint32_t>(robots.size()))];
        if (r.timers.empty()) break;
        const size_t i = in.Below(static_cast<uint32_t>(r.timers.size()));
        const uint64_t id = r.timers[i];
        r.timers.erase(r.timers.begin() + static_cast<std::ptrdiff_t>(i));
        r.c.OnTimer(id, out);
        Take(r, out);
        break;
      }
    }
    for (const Robot& r : robots) FUZZ_ASSERT(limits.LabelA(r.c.label().a) && r.c.label().n <= n);
  }
  return 0;
}
