#include "deploy/io/flow_io.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "deploy/io/numeric_csv.h"
#include "deploy/io/textproto.h"

namespace flotilla::deploy {

namespace {

struct Row {
  long i, j;
  double x, y, vx, vy;
  int line;
};

constexpr long kMaxCellIndex = 100'000;

}  // namespace

StatusOr<world::FlowField> ParseFlowCsv(const std::string& path, const std::string& text) {
  auto parsed = ParseNumericCsv(path, text, "i,j,x_m,y_m,vx_ms,vy_ms");
  if (!parsed.ok()) return parsed.status();
  auto bad = [&](int at, const std::string& what) {
    return Status::InvalidArgument(path + ":" + std::to_string(at) + ": " + what);
  };
  std::vector<Row> rows;
  for (const NumericRow& r : *parsed) {
    const std::vector<double>& v = r.values;
    // (A grid has as many cells as rows, far fewer than the bound.)
    if (v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]) || v[0] < 0 || v[1] < 0 || v[0] > kMaxCellIndex ||
        v[1] > kMaxCellIndex) {
      return bad(r.line, "cell indices must be whole numbers from 0 to " + std::to_string(kMaxCellIndex));
    }
    rows.push_back({static_cast<long>(v[0]), static_cast<long>(v[1]), v[2], v[3], v[4], v[5], r.line});
  }
  if (rows.empty()) return Status::InvalidArgument(path + ": no cells");
  const long cells = std::lround(std::sqrt(static_cast<double>(rows.size())));
  if (cells * cells != static_cast<long>(rows.size()) || cells < 2) {
    return Status::InvalidArgument(path + ": " + std::to_string(rows.size()) +
                                   " cells do not make a square grid of at least 2 x 2");
  }
  // The extent from the outermost centres: x(n-1) - x(0) = (n - 1) * 2h / n.
  double xmin = rows[0].x, xmax = rows[0].x;
  for (const Row& r : rows) {
    xmin = std::min(xmin, r.x);
    xmax = std::max(xmax, r.x);
  }
  const double half = (xmax - xmin) * cells / (2.0 * (cells - 1));
  if (!(half > 0)) return Status::InvalidArgument(path + ": the cells do not span any width");
  world::FlowField f = world::FlowField::Still(half, static_cast<int>(cells));
  std::vector<int> seen(static_cast<size_t>(cells * cells), 0);
  const double tol = 1e-6 + 1e-4 * f.cell_size();
  for (const Row& r : rows) {
    if (r.i >= cells || r.j >= cells) return bad(r.line, "cell (" + std::to_string(r.i) + ", " + std::to_string(r.j) + ") is outside a " + std::to_string(cells) + " x " + std::to_string(cells) + " grid");
    int& s = seen[static_cast<size_t>(r.j * cells + r.i)];
    if (s) return bad(r.line, "cell (" + std::to_string(r.i) + ", " + std::to_string(r.j) + ") given twice (first on line " + std::to_string(s) + ")");
    s = r.line;
    const world::Vec2 c = f.CellCentre(static_cast<int>(r.i), static_cast<int>(r.j));
    if (std::abs(c.x - r.x) > tol || std::abs(c.y - r.y) > tol) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "cell (%ld, %ld) is at (%.6g, %.6g) but the grid puts its centre at (%.6g, %.6g)",
                    r.i, r.j, r.x, r.y, c.x, c.y);
      return bad(r.line, buf);
    }
    f.cell(static_cast<int>(r.i), static_cast<int>(r.j)) = {r.vx, r.vy};
  }
  return f;
}

StatusOr<world::FlowField> LoadFlowCsv(const std::string& path) {
  auto text = ReadFile(path);
  if (!text.ok()) return text.status();
  return ParseFlowCsv(path, *text);
}

std::string FlowCsv(const world::FlowField& f) {
  std::string out = "i,j,x_m,y_m,vx_ms,vy_ms\n";
  char buf[160];
  for (int j = 0; j < f.cells(); ++j) {
    for (int i = 0; i < f.cells(); ++i) {
      const world::Vec2 c = f.CellCentre(i, j);
      std::snprintf(buf, sizeof buf, "%d,%d,%.6f,%.6f,%.6f,%.6f\n", i, j, c.x, c.y, f.cell(i, j).x, f.cell(i, j).y);
      out += buf;
    }
  }
  return out;
}

}  // namespace flotilla::deploy
