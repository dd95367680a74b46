// The dashboard's web server (civetweb): serves the page (monitor/web/,
// embedded in the program) and pushes scenes to every connected browser
// over a WebSocket (/ws), each client from its own sender thread with a
// one-scene mailbox: the latest scene wins, so a client that reads slowly
// or not at all skips scenes and slows nobody else. Clients send run
// controls as JSON text ({"op": "pause" | "resume" | "stop" |
// "rate", "value": x}), handed to `on_command`.
//
// Security: on a loopback address the server answers only requests whose
// Host is a loopback name (no DNS rebinding); anywhere else it requires the
// start's token, given once in the URL (?token=...) and then kept in a
// cookie. WebSocket upgrades must also come from the server's own origin,
// so that another site open in the browser cannot drive the run.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "monitor/foxglove_channel.h"
#include "monitor/scene.h"
#include "synth/status.h"

namespace flotilla::monitor {

struct WebOptions {
  std::string listen = "127.0.0.1:8350";  // ADDR:PORT; PORT 0 takes any free port
  // Required when `listen` is not a loopback address, whatever this says.
  bool require_token = false;
  std::string token;            // empty: generated (128 random bits, hex)
  int max_clients = 16;
  std::string web_root;         // serve the page from this folder instead (development)
  // Foxglove (/foxglove) is also open to pages of these origins (its web app).
  std::vector<std::string> foxglove_origins = {"https://app.foxglove.dev"};
};

struct WebStats {
  int clients = 0;
  uint64_t scenes_sent = 0, scenes_skipped = 0, bytes_sent = 0, clients_dropped = 0;
  uint64_t refused = 0;  // requests without the token or from a foreign origin
  int foxglove_clients = 0;
  uint64_t foxglove_dropped = 0;  // frames a slow Foxglove client lost
};

class WebServer {
 public:
  // `on_command` is called on a server thread with the client's JSON text.
  using CommandHandler = std::function<void(const std::string& json)>;
  static StatusOr<std::unique_ptr<WebServer>> Start(const WebOptions& options, CommandHandler on_command);
  virtual ~WebServer() = default;

  virtual void Publish(std::shared_ptr<const Scene> scene) = 0;
  // Foxglove's WebSocket protocol at /foxglove: the channels (a new run
  // replaces them), and a message on one (to the clients subscribed).
  virtual void FoxgloveAdvertise(std::vector<FoxgloveChannel> channels) = 0;
  virtual void FoxglovePublish(uint32_t channel, uint64_t time_ns, std::string_view payload) = 0;
  virtual int foxglove_clients() const = 0;
  virtual int port() const = 0;
  virtual bool token_required() const = 0;
  // The URL to open (with the token when one is required).
  virtual std::string url() const = 0;
  virtual WebStats stats() const = 0;
};

// A random token: 128 bits from the system's entropy, hex.
std::string NewToken();
// Whether `addr` (without port) is a loopback address or name.
bool IsLoopback(const std::string& addr);

}  // namespace flotilla::monitor
