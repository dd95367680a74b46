// The dashboard's files (monitor/web/), embedded in the program at build
// time (cmake/EmbedFiles.cmake), so that a monitor needs no files beside it.
#pragma once

#include <span>
#include <string_view>

namespace flotilla::monitor {

struct WebAsset {
  std::string_view path;  // "/index.html"
  std::string_view type;  // its Content-Type
  std::string_view data;
};

std::span<const WebAsset> WebAssets();

}  // namespace flotilla::monitor
