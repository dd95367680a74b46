// Small helpers for writing SVG by hand.
#pragma once

#include <cstdio>
#include <string>

namespace flotilla::monitor {

// A coordinate with one decimal.
inline std::string SvgNum(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

// Text made safe for SVG content and attributes.
inline std::string SvgEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace flotilla::monitor
