// A channel the Foxglove endpoint (/foxglove) advertises: what the web
// server is told to offer and the endpoint says to its clients.
#pragma once

#include <cstdint>
#include <string>

namespace flotilla::monitor {

struct FoxgloveChannel {
  uint32_t id = 0;
  std::string topic;
  std::string encoding = "protobuf";
  std::string schema_name;
  std::string schema;  // binary (a FileDescriptorSet); sent base64
};

}  // namespace flotilla::monitor
