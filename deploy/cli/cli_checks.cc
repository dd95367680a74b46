#include "deploy/cli/cli_checks.h"

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <vector>

namespace flotilla::deploy {

namespace {

// `test` on the value as a number; a word that is no number is said so.
// `desc` is what --help shows after the type (ASCII: CLI11 aligns by bytes).
CLI::Validator NumberCheck(const std::string& bound, const std::string& desc, bool (*test)(double, double, double),
                           double lo, double hi) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size()) return "must be a number (got " + text + ")";
        if (!test(v, lo, hi)) return "must be " + bound + " (got " + text + ")";
        return {};
      },
      desc);
}

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string HelpNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

CLI::Validator AtLeast(double lo) {
  return NumberCheck("≥ " + HelpNumber(lo), ">=" + HelpNumber(lo), [](double v, double l, double) { return v >= l; }, lo, 0);
}

CLI::Validator Above(double lo) {
  return NumberCheck("> " + HelpNumber(lo), ">" + HelpNumber(lo), [](double v, double l, double) { return v > l; }, lo, 0);
}

CLI::Validator Within(double lo, double hi) {
  return NumberCheck("from " + HelpNumber(lo) + " to " + HelpNumber(hi), HelpNumber(lo) + ".." + HelpNumber(hi),
                     [](double v, double l, double h) { return v >= l && v <= h; }, lo, hi);
}

std::optional<std::string> SuggestFlag(const CLI::App& app, const std::string& error) {
  // The subcommand the flags were given to (the deepest one parsed).
  const CLI::App* at = &app;
  for (bool deeper = true; deeper;) {
    deeper = false;
    for (const CLI::App* sub : at->get_subcommands()) {
      at = sub;
      deeper = true;
      break;
    }
  }
  std::istringstream words(error);
  for (std::string w; words >> w;) {
    if (w.rfind("--", 0) != 0 || w.size() < 4) continue;
    const std::string given = w.substr(0, w.find('='));
    std::string best;
    size_t best_d = 3;
    for (const CLI::Option* o : at->get_options()) {
      for (const std::string& name : o->get_lnames()) {
        const size_t d = EditDistance(given, "--" + name);
        if (d < best_d) best_d = d, best = "--" + name;
      }
    }
    if (!best.empty()) return given + ": did you mean " + best + "?";
  }
  return std::nullopt;
}

}  // namespace flotilla::deploy
