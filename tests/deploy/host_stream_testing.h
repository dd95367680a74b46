// What a host says, fed to a reader in pieces of `piece` bytes, as a pipe
// may hand it over: the events it gives, the test failed if it refuses.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "deploy/launch/host_stream.h"

namespace flotilla::deploy {

inline std::vector<HostEvent> FeedInPieces(HostStreamReader& r, const std::string& bytes, size_t piece) {
  std::vector<HostEvent> out;
  for (size_t i = 0; i < bytes.size(); i += piece) {
    auto e = r.Feed(bytes.data() + i, std::min(piece, bytes.size() - i));
    EXPECT_TRUE(e.ok()) << e.status();
    if (!e.ok()) break;
    out.insert(out.end(), e->begin(), e->end());
  }
  return out;
}

}  // namespace flotilla::deploy
