// The world's side of latching, shared by the in-process agent level and
// flotilla-world: contacts between free connectors of two sub-assemblies,
// which become bonds when both robots keep them and are released on either
// robot's word, on a deadline, or when a robot dies. A sub-assembly has one
// undecided contact at a time (its robots are reserved until it is decided).
// Owns the Assemblies (bonds, layouts, yield). Not thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "synth/target.h"
#include "world/assemblies.h"

namespace flotilla::world {

class LatchTable {
 public:
  struct Latch {
    int a = -1, sa = 0, b = -1, sb = 0;
    uint64_t id = 0;  // unique and increasing, never 0
    bool keep_a = false, keep_b = false, bonded = false;
  };
  enum class KeepResult { kNoLatch, kWaiting, kBonded, kCannotBond };

  LatchTable(const synth::Target& target, int modules);

  const Assemblies& assemblies() const { return a_; }
  int modules() const { return a_.modules(); }
  int connectors() const { return a_.connectors(); }

  // Whether a contact may open between these connectors now: different
  // sub-assemblies, neither awaiting another contact, both robots alive,
  // both connectors free, and the geometry fits.
  bool CanOpen(int a, int sa, int b, int sb) const;
  // Opens it (CanOpen must hold) and returns its id.
  uint64_t Open(int a, int sa, int b, int sb);

  // The latch at a connector, or null.
  const Latch* At(int robot, int slot) const;
  const Latch* Find(uint64_t id) const;

  // `robot` keeps its end of latch `id` at `slot`. When both ends are kept
  // the contact becomes a bond (kBonded). kCannotBond: the bodies would
  // overlap (impossible while the sub-assemblies are reserved); the caller
  // releases the latch.
  KeepResult Keep(int robot, int slot, uint64_t id);
  // Releases latch `id` (the one at a connector: `At`), returning it as it was.
  std::optional<Latch> Release(uint64_t id);
  // The robot died: every latch of it is released (returned), and it never
  // takes part in a contact again.
  std::vector<Latch> Kill(int robot);
  // A robot given up for dead came back (its liveliness returned): it may
  // meet others again, with no latch (it was told of every release).
  void Revive(int robot);

  bool alive(int robot) const { return alive_[robot] != 0; }
  int alive_count() const { return alive_count_; }
  bool reserved(int robot) const { return reserved_[robot] != 0; }
  uint64_t links() const { return links_; }
  uint64_t unlinks() const { return unlinks_; }
  uint64_t contacts() const { return next_id_ - 1; }

 private:
  struct Entry {
    Latch latch;
    std::vector<int> reserved;  // robots whose sub-assemblies wait on this contact
  };
  size_t Port(int robot, int slot) const { return static_cast<size_t>(robot) * (n_ + 1) + slot; }
  void Unreserve(Entry& e);

  const int n_;
  Assemblies a_;
  std::unordered_map<uint64_t, Entry> latches_;
  std::vector<uint64_t> latch_at_;  // by port: the latch id there, 0 for none
  std::vector<char> reserved_, alive_;
  int alive_count_;
  uint64_t next_id_ = 1;
  uint64_t links_ = 0, unlinks_ = 0;
};

}  // namespace flotilla::world
