// The Foxglove WebSocket protocol (foxglove.websocket.v1, and the SDK's
// foxglove.sdk.v1, whose wire format is the same: the subprotocol the
// client offered is echoed) at /foxglove on the monitor's web server, so
// that Foxglove connects to a running swarm or a replay: serverInfo, then
// advertise (Protobuf channels with their FileDescriptorSet schemas), the
// client's subscribe and unsubscribe, and binary message data (opcode 1,
// u32 subscription, u64 timestamp ns, payload). Read-only: no client
// publishing, no parameters. Each client has its own sender and a bounded
// queue that drops its oldest frames when full, so a slow client slows
// nobody. Part of the web server (civetweb); used through WebServer.
#pragma once

#include <civetweb.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "monitor/foxglove_channel.h"

namespace flotilla::monitor {

class FoxgloveEndpoint {
 public:
  // `allowed(conn)` says whether a connection may open (token, origin).
  FoxgloveEndpoint(mg_context* ctx, std::function<bool(const mg_connection*)> allowed, size_t queue_frames = 4096);
  ~FoxgloveEndpoint();  // before the context stops

  // The channels (a new run replaces them: clients get unadvertise, advertise).
  void Advertise(std::vector<FoxgloveChannel> channels);
  void Publish(uint32_t channel, uint64_t time_ns, std::string_view payload);
  int clients() const;
  uint64_t dropped() const { return dropped_.load(); }

 private:
  struct Client {
    mg_connection* conn = nullptr;
    std::mutex mu;
    std::condition_variable cv;
    std::deque<std::pair<bool, std::string>> queue;  // (binary, frame)
    std::map<uint32_t, uint32_t> subs;                // subscription -> channel
    std::map<uint32_t, uint32_t> by_channel;          // channel -> subscription
    bool closing = false;
    std::thread sender;
  };
  static int OnConnect(const mg_connection* conn, void* self);
  static void OnReady(mg_connection* conn, void* self);
  static int OnData(mg_connection* conn, int bits, char* data, size_t len, void* self);
  static void OnClose(const mg_connection* conn, void* self);
  void Push(Client& c, bool binary, std::string frame);
  void SendLoop(Client& c);
  std::string AdvertiseJson() const;

  std::function<bool(const mg_connection*)> allowed_;
  const size_t queue_frames_;
  const char* protocols_[2] = {"foxglove.websocket.v1", "foxglove.sdk.v1"};
  mg_websocket_subprotocols subprotocols_{2, protocols_};
  mutable std::mutex mu_;
  std::map<const mg_connection*, std::shared_ptr<Client>> clients_;
  std::vector<FoxgloveChannel> channels_;
  std::atomic<uint64_t> dropped_{0};
  const std::string session_;
};

}  // namespace flotilla::monitor
