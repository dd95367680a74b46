#include "deploy/io/numeric_csv.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace flotilla::deploy {

StatusOr<std::vector<NumericRow>> ParseNumericCsv(const std::string& path, const std::string& text,
                                                  const std::string& header) {
  const size_t width = static_cast<size_t>(std::count(header.begin(), header.end(), ',')) + 1;
  const std::string first = header.substr(0, header.find(',') + 1);
  std::istringstream in(text);
  std::vector<NumericRow> rows;
  std::string line;
  int n = 0;
  auto bad = [&](const std::string& what) {
    return Status::InvalidArgument(path + ":" + std::to_string(n) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (rows.empty() && line.rfind(first, 0) == 0) {
      if (line != header) return bad("expected the header " + header);
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (cells.size() != width) {
      return bad("expected " + std::to_string(width) + " values (" + header + "), found " + std::to_string(cells.size()));
    }
    NumericRow row{n, {}};
    for (const std::string& c : cells) {
      double v = 0;
      try {
        size_t used = 0;
        v = std::stod(c, &used);
        if (used != c.size() || !std::isfinite(v)) throw std::invalid_argument(c);
      } catch (...) {
        return bad("\"" + c + "\" is not a number");
      }
      row.values.push_back(v);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace flotilla::deploy
