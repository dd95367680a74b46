#include "world/latch_table.h"

namespace flotilla::world {

LatchTable::LatchTable(const synth::Target& target, int modules)
    : n_(target.connectors()), a_(target, modules), latch_at_(static_cast<size_t>(modules) * (n_ + 1), 0),
      reserved_(modules, 0), alive_(modules, 1), alive_count_(modules) {}

bool LatchTable::CanOpen(int a, int sa, int b, int sb) const {
  if (a == b || a_.component(a) == a_.component(b)) return false;
  if (reserved_[a] || reserved_[b] || !alive_[a] || !alive_[b]) return false;
  if (a_.partner(a, sa) >= 0 || a_.partner(b, sb) >= 0) return false;
  if (latch_at_[Port(a, sa)] != 0 || latch_at_[Port(b, sb)] != 0) return false;
  return a_.Fits(a, sa, b, sb);
}

uint64_t LatchTable::Open(int a, int sa, int b, int sb) {
  const uint64_t id = next_id_++;
  Entry& e = latches_[id];
  e.latch = {a, sa, b, sb, id, false, false, false};
  for (int m : a_.members(a_.component(a))) e.reserved.push_back(m);
  for (int m : a_.members(a_.component(b))) e.reserved.push_back(m);
  for (int m : e.reserved) reserved_[m] = 1;
  latch_at_[Port(a, sa)] = latch_at_[Port(b, sb)] = id;
  return id;
}

const LatchTable::Latch* LatchTable::At(int robot, int slot) const { return Find(latch_at_[Port(robot, slot)]); }

const LatchTable::Latch* LatchTable::Find(uint64_t id) const {
  if (id == 0) return nullptr;
  auto it = latches_.find(id);
  return it == latches_.end() ? nullptr : &it->second.latch;
}

void LatchTable::Unreserve(Entry& e) {
  for (int m : e.reserved) reserved_[m] = 0;
  e.reserved.clear();
}

LatchTable::KeepResult LatchTable::Keep(int robot, int slot, uint64_t id) {
  auto it = latches_.find(id);
  if (it == latches_.end() || latch_at_[Port(robot, slot)] != id) return KeepResult::kNoLatch;
  Latch& L = it->second.latch;
  (robot == L.a && slot == L.sa ? L.keep_a : L.keep_b) = true;
  if (!L.keep_a || !L.keep_b || L.bonded) return KeepResult::kWaiting;
  if (!a_.Bond(L.a, L.sa, L.b, L.sb)) return KeepResult::kCannotBond;
  L.bonded = true;
  ++links_;
  Unreserve(it->second);
  return KeepResult::kBonded;
}

std::optional<LatchTable::Latch> LatchTable::Release(uint64_t id) {
  auto it = latches_.find(id);
  if (it == latches_.end()) return std::nullopt;
  const Latch L = it->second.latch;
  if (L.bonded) {
    a_.Unbond(L.a, L.sa);
    ++unlinks_;
  }
  Unreserve(it->second);
  latch_at_[Port(L.a, L.sa)] = latch_at_[Port(L.b, L.sb)] = 0;
  latches_.erase(it);
  return L;
}

std::vector<LatchTable::Latch> LatchTable::Kill(int robot) {
  std::vector<Latch> out;
  if (!alive_[robot]) return out;
  alive_[robot] = 0;
  --alive_count_;
  for (int s = 1; s <= n_; ++s) {
    if (auto L = Release(latch_at_[Port(robot, s)])) out.push_back(*L);
  }
  return out;
}

void LatchTable::Revive(int robot) {
  if (alive_[robot]) return;
  alive_[robot] = 1;
  ++alive_count_;
}

}  // namespace flotilla::world
