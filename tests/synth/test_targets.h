// The targets of docs/grammar.md §7.1, built in code (independently of the files
// shipped in deploy/targets), and helpers to write expected rulesets.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "synth/rule_text.h"
#include "synth/ruleset.h"
#include "synth/synthesis.h"
#include "synth/target.h"

namespace flotilla::synth::testing {

using Cells = std::vector<std::pair<int, int>>;

// N = 4 lattice target: bonds join every two cells at distance 1.
inline Target Lattice(const Cells& cells, std::string name = "") {
  TargetSpec spec;
  spec.name = std::move(name);
  spec.connectors = 4;
  for (auto c : cells) spec.cells.push_back(c);
  for (size_t i = 0; i < cells.size(); ++i) {
    for (size_t j = i + 1; j < cells.size(); ++j) {
      const int dx = cells[i].first - cells[j].first, dy = cells[i].second - cells[j].second;
      if (dx * dx + dy * dy == 1) spec.bonds.push_back({static_cast<int>(i), static_cast<int>(j), 0, 0});
    }
  }
  auto t = Target::Build(spec);
  EXPECT_TRUE(t.ok()) << t.status();
  return std::move(t).value();
}

inline Target AbstractPath(int k) {
  TargetSpec spec;
  spec.name = "abs" + std::to_string(k);
  spec.abstract = true;
  spec.cells.resize(k);
  for (int i = 0; i + 1 < k; ++i) spec.bonds.push_back({i, i + 1, 0, 0});
  auto t = Target::Build(spec);
  EXPECT_TRUE(t.ok()) << t.status();
  return std::move(t).value();
}

inline Cells ChainCells(int k) {
  Cells c;
  for (int i = 0; i < k; ++i) c.push_back({i, 0});
  return c;
}

inline const Cells kCross6 = {{0, 1}, {-1, 0}, {0, 0}, {1, 0}, {0, -1}, {0, -2}};
inline const Cells kL4 = {{0, 2}, {0, 1}, {0, 0}, {1, 0}};
inline const Cells kJ4 = {{0, 2}, {0, 1}, {0, 0}, {-1, 0}};
inline const Cells kL5 = {{0, 2}, {0, 1}, {0, 0}, {1, 0}, {2, 0}};
inline const Cells kTripod7 = {{-2, 0}, {-1, 0}, {0, 0}, {1, 0}, {2, 0}, {0, -1}, {0, -2}};
inline const Cells kPlus9 = {{0, 2}, {0, 1}, {-2, 0}, {-1, 0}, {0, 0}, {1, 0}, {2, 0}, {0, -1}, {0, -2}};

// Every target of spec 7.1 by name.
inline Target Named(const std::string& name) {
  if (name == "chain4") return Lattice(ChainCells(4), name);
  if (name == "chain6") return Lattice(ChainCells(6), name);
  if (name == "chain10") return Lattice(ChainCells(10), name);
  if (name == "cross6") return Lattice(kCross6, name);
  if (name == "L4") return Lattice(kL4, name);
  if (name == "L5") return Lattice(kL5, name);
  if (name == "tripod7") return Lattice(kTripod7, name);
  if (name == "plus9") return Lattice(kPlus9, name);
  if (name == "abs4") return AbstractPath(4);
  if (name == "abs6") return AbstractPath(6);
  if (name == "abs10") return AbstractPath(10);
  ADD_FAILURE() << "no target " << name;
  return AbstractPath(1);
}

// A synthesis the test expects to succeed, with its trace (for the
// invariant checks).
inline Synthesis Synth(const Target& t, Algorithm a = Algorithm::kRgs, int smax = 2, std::vector<int> flip = {}) {
  SynthOptions o;
  o.algorithm = a;
  o.smax = smax;
  o.flip = std::move(flip);
  o.record_trace = true;
  auto s = Synthesize(t, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return std::move(s).value();
}

// Rules in the paper's notation; every update in `reverse` is a reverse update.
inline Ruleset Rules(int n, const std::vector<std::string>& links, const std::vector<std::string>& updates,
                     const std::vector<std::string>& reverse) {
  std::vector<Rule> rules;
  auto add = [&](const std::vector<std::string>& list, bool rev) {
    for (const std::string& s : list) {
      auto r = ParsePaperRule(s, n, rev);
      EXPECT_TRUE(r.ok()) << r.status();
      if (r.ok()) rules.push_back(*r);
    }
  };
  add(links, false);
  add(updates, false);
  add(reverse, true);
  return Ruleset(n, std::move(rules));
}

}  // namespace flotilla::synth::testing
