// CSV files of numbers as flotilla reads them (flow fields, tracks): an
// optional header line that must be exactly the expected one, `#` comments
// and blank lines skipped, every other line `width` numbers. Errors name the
// file and the line.
#pragma once

#include <string>
#include <vector>

#include "synth/status.h"

namespace flotilla::deploy {

struct NumericRow {
  int line = 0;
  std::vector<double> values;
};

StatusOr<std::vector<NumericRow>> ParseNumericCsv(const std::string& path, const std::string& text,
                                                  const std::string& header);

}  // namespace flotilla::deploy
