// The samples the world receives (robot statuses, latch requests, rule
// events, link messages for its relay), decoded, with any field values:
// checked as WorldHost checks their content (agent/sample_checks.h), and
// those that hold applied as WorldHost applies them: a latch request to the
// latch table (kept, bonded, released), a rule event to the run's recorder.
// Contacts open, and robots die and come back, as the input says; at the
// end the recorded history is checked. Run controls are checked against
// the run's key. Properties: nothing crashes; the latch table never counts
// more unlinks than links; a run control is taken exactly when it is
// signed with the key by its sender and newer than that sender's last.
#include <array>
#include <cstring>
#include <map>
#include <algorithm>
#include <vector>

#include "agent/sample_checks.h"
#include "idl/bus.h"
#include "idl/control_auth.h"
#include "tests/fuzz/fuzz_files.h"
#include "tests/fuzz/fuzz_input.h"
#include "tests/fuzz/fuzz_swarm.h"
#include "world/history.h"
#include "world/latch_table.h"
#include "world/run_recorder.h"

using namespace flotilla;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fuzz::FuzzSwarm& sw = fuzz::TheSwarm();
  constexpr int kModules = fuzz::FuzzSwarm::kModules;
  const agent::SampleLimits limits(sw.rules, kModules);
  const uint32_t n = limits.connectors();
  world::LatchTable table(sw.target, kModules);
  world::RunRecorder recorder(sw.rules, kModules, true);
  fuzz::FuzzInput in(data, size);
  bus::ControlKey key{};
  for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<uint8_t>(i * 7 + 1);
  bus::ControlVerifier verifier(key);
  std::map<uint8_t, uint64_t> newest;  // by sender (the first GUID byte; the rest 0)
  double t = 0;
  for (int step = 0; step < 4096 && !in.empty(); ++step) {
    t += 0.5;
    switch (in.Below(8)) {
      case 7: {  // a virtual-time report: counts of any length, read as the world reads them
        constexpr int kHosts = kModules / fuzz::FuzzSwarm::kRobotsPerHost;
        std::vector<uint64_t> links(in.Below(kHosts + 3));
        for (uint64_t& v : links) v = in.Take<uint64_t>();
        flotilla_dds_TimeReport r{};
        r.host = in.Near(kHosts);
        r.round = in.Take<uint64_t>();
        r.next_ns = in.Take<int64_t>();
        r.sent_ns = in.Take<int64_t>();
        r.links_to._buffer = links.data();
        r.links_to._length = r.links_to._maximum = static_cast<uint32_t>(links.size());
        if (agent::TimeReportProblem(kHosts, r)) break;
        std::vector<uint64_t> kept(kHosts);
        std::copy(r.links_to._buffer, r.links_to._buffer + r.links_to._length, kept.begin());
        FUZZ_ASSERT(r.host < static_cast<uint32_t>(kHosts) && r.next_ns >= 0 && r.sent_ns >= 0);
        break;
      }
      case 0: {  // the world's own encounter
        const int a = static_cast<int>(in.Below(kModules)), b = static_cast<int>(in.Below(kModules));
        const int sa = 1 + static_cast<int>(in.Below(n)), sb = 1 + static_cast<int>(in.Below(n));
        if (a != b && table.alive(a) && table.alive(b) && table.CanOpen(a, sa, b, sb)) table.Open(a, sa, b, sb);
        break;
      }
      case 1: {
        flotilla_dds_RobotStatus s{};
        s.robot_id = in.Near(kModules);
        s.label_a = in.Near(32);
        s.label_n = static_cast<uint8_t>(in.Near(n));
        s.connectors = static_cast<uint16_t>(in.Near(n));
        (void)agent::StatusProblem(limits, s);
        break;
      }
      case 2: {
        flotilla_dds_LatchRequest q{};
        q.robot = in.Near(kModules);
        q.slot = static_cast<uint8_t>(in.Near(n));
        q.contact = in.Near(static_cast<uint32_t>(table.contacts()) + 2);
        q.keep = in.Take<uint8_t>() & 1;
        q.reason = static_cast<uint8_t>(in.Near(2));
        if (!limits.Robot(q.robot) || agent::LatchRequestProblem(limits, q)) break;
        const int robot = static_cast<int>(q.robot);
        if (!table.alive(robot)) break;
        const world::LatchTable::Latch* L = table.At(robot, q.slot);
        if (!L || L->id != q.contact) break;
        if (!q.keep) {
          if (auto gone = table.Release(q.contact); gone && gone->bonded) {
            recorder.OnBondLost(t, gone->a, gone->sa, gone->b, gone->sb);
          }
          break;
        }
        if (table.Keep(robot, q.slot, q.contact) == world::LatchTable::KeepResult::kCannotBond) {
          table.Release(q.contact);
        }
        break;
      }
      case 3: {
        flotilla_dds_RuleEvent e{};
        e.robot = in.Near(kModules);
        e.kind = static_cast<uint8_t>(in.Near(3));
        e.txn = in.Near(64);
        e.rule = in.Near(static_cast<uint32_t>(sw.rules.rules().size()));
        e.swapped = in.Take<uint8_t>() & 1;
        e.coordinator = in.Take<uint8_t>() & 1;
        e.slot = static_cast<uint8_t>(in.Near(n));
        e.peer = in.Near(kModules);
        e.before_a = in.Near(32);
        e.before_n = static_cast<uint16_t>(in.Near(n));
        e.after_a = in.Near(32);
        e.after_n = static_cast<uint16_t>(in.Near(n));
        if (!limits.Robot(e.robot) || agent::RuleEventProblem(limits, e)) break;
        if (e.kind == bus::kResetEvent) {
          recorder.OnReset(t, static_cast<int>(e.robot));
          break;
        }
        recorder.OnApplied(static_cast<int>(e.robot), static_cast<int>(e.peer), agent::AppliedOf(e), t,
                           table.assemblies());
        break;
      }
      case 4: {
        flotilla_dds_LinkMessage m{};
        m.src = in.Near(kModules);
        m.dst = in.Near(kModules);
        m.src_slot = static_cast<uint8_t>(in.Near(n));
        m.dst_slot = static_cast<uint8_t>(in.Near(n));
        (void)agent::RelayProblem(limits, m);
        break;
      }
      case 6: {  // a run control: signed or not, altered or not, replayed or not
        flotilla_dds_RunControl c{};
        c.run_id = in.Take<uint32_t>();
        c.command = static_cast<uint8_t>(in.Near(5));
        c.real_time_factor = in.Take<double>();
        c.seq = 1 + in.Below(64);
        dds_guid_t sender{};
        sender.v[0] = static_cast<uint8_t>(in.Below(4));
        const uint8_t how = in.Take<uint8_t>();
        const bool sign = how & 1, alter = how & 2;
        if (sign) {
          bus::SignControl(key, sender, c);
        } else {
          for (uint8_t& b : c.mac) b = in.Take<uint8_t>();
        }
        if (alter) c.run_id ^= 1;  // after signing: the signature no longer holds
        const bool should = sign && !alter && c.seq > newest[sender.v[0]];
        const bool took = verifier.Check(sender, c) == nullptr;
        FUZZ_ASSERT(took == should);  // (a random MAC that holds would be a finding too)
        if (took) newest[sender.v[0]] = c.seq;
        break;
      }
      default: {  // a robot's liveliness lost, or back
        const int r = static_cast<int>(in.Below(kModules));
        if (table.alive(r)) {
          table.Kill(r);
        } else {
          table.Revive(r);
        }
        break;
      }
    }
  }
  FUZZ_ASSERT(table.links() >= table.unlinks());
  const world::History h = recorder.TakeHistory();
  world::CheckHistory(h, sw.rules, 10.0);
  return 0;
}
