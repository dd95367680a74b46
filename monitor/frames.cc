#include "monitor/frames.h"

#include <cstring>
#include <nlohmann/json.hpp>

#include "monitor/tracker.h"

namespace flotilla::monitor {

namespace {

// Little-endian appends (x86 and ARM Linux are little-endian; the bytes
// are laid out explicitly all the same).
void Put8(std::string& b, uint8_t v) { b.push_back(static_cast<char>(v)); }
void Put16(std::string& b, uint16_t v) {
  Put8(b, v & 0xFF);
  Put8(b, v >> 8);
}
void Put32(std::string& b, uint32_t v) {
  Put16(b, v & 0xFFFF);
  Put16(b, v >> 16);
}
void Put64(std::string& b, uint64_t v) {
  Put32(b, v & 0xFFFFFFFFu);
  Put32(b, v >> 32);
}
void PutF64(std::string& b, double v) {
  uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  Put64(b, u);
}

void PutRobot(std::string& b, uint32_t id, const SceneRobot& r) {
  Put32(b, id);
  Put32(b, r.label_a);
  Put8(b, r.label_n);
  Put8(b, r.latched);
  Put8(b, r.bonded);
  Put8(b, r.flags);
  Put32(b, r.assembly);
  Put32(b, r.committed);
  Put32(b, r.aborted);
}

std::string RobotFrame(const Scene& s, ClientFrames& c) {
  const size_t n = s.robots.size();
  const bool keyframe = !c.keyframe_sent || c.robots.size() != n;
  const bool poses = s.spatial && s.qx.size() == n && (keyframe || c.pose_seq != s.pose_seq);
  std::vector<uint32_t> changed;
  for (size_t r = 0; r < n; ++r) {
    if (keyframe || !(s.robots[r] == c.robots[r])) changed.push_back(static_cast<uint32_t>(r));
  }
  if (!poses && changed.empty()) return {};
  std::string b;
  b.reserve(kRobotHeaderBytes + (poses ? n * kPoseRecordBytes + 2 : 0) + changed.size() * kRobotRecordBytes);
  Put8(b, 1);
  Put8(b, static_cast<uint8_t>((poses ? 1 : 0) | (keyframe ? 2 : 0)));
  Put16(b, 0);
  Put32(b, static_cast<uint32_t>(n));
  Put32(b, static_cast<uint32_t>(changed.size()));
  Put32(b, 0);
  PutF64(b, s.sim_t);
  Put64(b, static_cast<uint64_t>(s.pose_stamp_ns));
  Put64(b, static_cast<uint64_t>(s.made_ns));
  PutF64(b, s.pose_scale_m);
  if (poses) {
    for (size_t r = 0; r < n; ++r) {
      Put16(b, static_cast<uint16_t>(s.qx[r]));
      Put16(b, static_cast<uint16_t>(s.qy[r]));
      Put16(b, s.qyaw[r]);
    }
    if (b.size() % 4) Put16(b, 0);  // the records that follow start on 4 bytes
    c.pose_seq = s.pose_seq;
  }
  for (uint32_t r : changed) PutRobot(b, r, s.robots[r]);
  c.robots = s.robots;
  c.keyframe_sent = true;
  return b;
}

std::string StateFrame(const Scene& s, ClientFrames& c) {
  using nlohmann::json;
  std::string out = "{\"type\":\"state\",\"run\":" + s.run_json;
  bool any = s.run_json != c.last_run_json;
  c.last_run_json = s.run_json;
  if (s.tables_json && s.tables_version != c.tables_version) {
    out += ",\"tables\":" + *s.tables_json;
    c.tables_version = s.tables_version;
    any = true;
  }
  if (s.assemblies_json && s.layout_version != c.layout_version) {
    out += ",\"assemblies\":" + *s.assemblies_json;
    c.layout_version = s.layout_version;
    any = true;
  }
  if (c.timeline_sent > s.timeline.size()) c.timeline_sent = 0;
  if (c.timeline_sent < s.timeline.size()) {
    json pts = json::array();
    for (size_t i = c.timeline_sent; i < s.timeline.size(); ++i) pts.push_back({s.timeline[i].first, s.timeline[i].second});
    out += ",\"yield\":" + json{{"from", c.timeline_sent}, {"points", pts}}.dump();
    c.timeline_sent = s.timeline.size();
    any = true;
  }
  if (!s.faults.empty() && s.faults.back().index >= c.next_fault) {
    json items = json::array();
    for (const Fault& f : s.faults) {
      if (f.index < c.next_fault) continue;
      items.push_back({{"i", f.index}, {"t", f.t}, {"kind", FaultName(f.kind)}, {"robots", f.robots},
                       {"detail", f.detail}});
    }
    out += ",\"faults\":" + json{{"items", items}}.dump();
    c.next_fault = s.faults.back().index + 1;
    any = true;
  }
  out += "}";
  return any ? out : std::string();
}

}  // namespace

std::vector<Frame> EncodeScene(const Scene& s, ClientFrames& c) {
  std::vector<Frame> out;
  if (c.run_version != s.run_version) {
    // A new run (or the first): its hello, then everything from scratch.
    c = ClientFrames{};
    c.run_version = s.run_version;
    if (s.hello) out.push_back({false, *s.hello});
  }
  if (std::string b = RobotFrame(s, c); !b.empty()) out.push_back({true, std::move(b)});
  if (std::string t = StateFrame(s, c); !t.empty()) out.push_back({false, std::move(t)});
  return out;
}

}  // namespace flotilla::monitor
