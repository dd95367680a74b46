#include "synth/random_tree.h"

#include <random>
#include <set>
#include <unordered_map>

namespace flotilla::synth {

namespace {
constexpr std::pair<int, int> kSteps[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};

int64_t Key(int x, int y) { return (static_cast<int64_t>(x) << 32) ^ static_cast<uint32_t>(y); }
}  // namespace

std::vector<std::pair<int, int>> RandomTreeCells(int size, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::pair<int, int>> cells{{0, 0}};
  std::unordered_map<int64_t, int> occupied{{Key(0, 0), 0}};
  auto neighbours = [&](int x, int y) {
    int count = 0;
    for (auto [dx, dy] : kSteps) count += occupied.count(Key(x + dx, y + dy)) ? 1 : 0;
    return count;
  };
  // Frontier: free cells with exactly one occupied neighbour (kept in a set so
  // that the draw is independent of hash order).
  std::set<std::pair<int, int>> frontier;
  auto refresh = [&](int x, int y) {
    for (auto [dx, dy] : kSteps) {
      const int nx = x + dx, ny = y + dy;
      if (occupied.count(Key(nx, ny))) continue;
      if (neighbours(nx, ny) == 1) {
        frontier.insert({nx, ny});
      } else {
        frontier.erase({nx, ny});
      }
    }
  };
  refresh(0, 0);
  while (static_cast<int>(cells.size()) < size && !frontier.empty()) {
    auto it = frontier.begin();
    std::advance(it, std::uniform_int_distribution<size_t>(0, frontier.size() - 1)(rng));
    const auto cell = *it;
    frontier.erase(it);
    occupied[Key(cell.first, cell.second)] = static_cast<int>(cells.size());
    cells.push_back(cell);
    refresh(cell.first, cell.second);
  }
  return cells;
}

StatusOr<Target> LatticeTree(const std::vector<std::pair<int, int>>& cells, std::string name) {
  TargetSpec spec;
  spec.name = std::move(name);
  spec.connectors = 4;
  std::unordered_map<int64_t, int> index;
  for (size_t i = 0; i < cells.size(); ++i) {
    spec.cells.push_back(cells[i]);
    index[Key(cells[i].first, cells[i].second)] = static_cast<int>(i);
  }
  for (size_t i = 0; i < cells.size(); ++i) {
    for (auto [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
      auto it = index.find(Key(cells[i].first + dx, cells[i].second + dy));
      if (it != index.end()) {
        spec.bonds.push_back({static_cast<int>(std::min<size_t>(i, it->second)),
                              static_cast<int>(std::max<size_t>(i, it->second)), 0, 0});
      }
    }
  }
  return Target::Build(spec);
}

Target RandomTree(int size, uint64_t seed) {
  auto t = LatticeTree(RandomTreeCells(size, seed), "random" + std::to_string(size) + "_" + std::to_string(seed));
  return std::move(t).value();  // a frontier tree is always a valid target
}

}  // namespace flotilla::synth
