#include "monitor/foxglove_endpoint.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <nlohmann/json.hpp>

namespace flotilla::monitor {

namespace {

std::string Base64(std::string_view in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = static_cast<uint8_t>(in[i]) << 16 | static_cast<uint8_t>(in[i + 1]) << 8 | static_cast<uint8_t>(in[i + 2]);
    out += k[v >> 18];
    out += k[(v >> 12) & 63];
    out += k[(v >> 6) & 63];
    out += k[v & 63];
  }
  if (i < in.size()) {
    const uint32_t v = static_cast<uint8_t>(in[i]) << 16 | (i + 1 < in.size() ? static_cast<uint8_t>(in[i + 1]) << 8 : 0);
    out += k[v >> 18];
    out += k[(v >> 12) & 63];
    out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace

FoxgloveEndpoint::FoxgloveEndpoint(mg_context* ctx, std::function<bool(const mg_connection*)> allowed, size_t queue_frames)
    : allowed_(std::move(allowed)),
      queue_frames_(queue_frames),
      session_(std::to_string(std::chrono::system_clock::now().time_since_epoch().count())) {
  mg_set_websocket_handler_with_subprotocols(ctx, "/foxglove", &subprotocols_, &FoxgloveEndpoint::OnConnect,
                                             &FoxgloveEndpoint::OnReady, &FoxgloveEndpoint::OnData,
                                             &FoxgloveEndpoint::OnClose, this);
}

FoxgloveEndpoint::~FoxgloveEndpoint() = default;

std::string FoxgloveEndpoint::AdvertiseJson() const {
  nlohmann::json channels = nlohmann::json::array();
  for (const FoxgloveChannel& c : channels_) {
    channels.push_back({{"id", c.id},
                        {"topic", c.topic},
                        {"encoding", c.encoding},
                        {"schemaName", c.schema_name},
                        {"schema", Base64(c.schema)},
                        {"schemaEncoding", "protobuf"}});
  }
  return nlohmann::json{{"op", "advertise"}, {"channels", channels}}.dump();
}

void FoxgloveEndpoint::Advertise(std::vector<FoxgloveChannel> channels) {
  std::lock_guard<std::mutex> lock(mu_);
  nlohmann::json gone = nlohmann::json::array();
  for (const FoxgloveChannel& c : channels_) gone.push_back(c.id);
  channels_ = std::move(channels);
  const std::string advertise = AdvertiseJson();
  for (auto& [conn, c] : clients_) {
    {
      std::lock_guard<std::mutex> cl(c->mu);
      c->subs.clear();
      c->by_channel.clear();
    }
    if (!gone.empty()) Push(*c, false, nlohmann::json{{"op", "unadvertise"}, {"channelIds", gone}}.dump());
    Push(*c, false, advertise);
  }
}

void FoxgloveEndpoint::Publish(uint32_t channel, uint64_t time_ns, std::string_view payload) {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& [conn, c] : clients_) {
    uint32_t sub = 0;
    {
      std::lock_guard<std::mutex> cl(c->mu);
      auto it = c->by_channel.find(channel);
      if (it == c->by_channel.end()) continue;
      sub = it->second;
    }
    std::string f(13 + payload.size(), '\0');
    f[0] = 0x01;  // message data
    std::memcpy(f.data() + 1, &sub, 4);  // little-endian host
    std::memcpy(f.data() + 5, &time_ns, 8);
    std::memcpy(f.data() + 13, payload.data(), payload.size());
    Push(*c, true, std::move(f));
  }
}

int FoxgloveEndpoint::clients() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(clients_.size());
}

void FoxgloveEndpoint::Push(Client& c, bool binary, std::string frame) {
  std::lock_guard<std::mutex> cl(c.mu);
  if (c.queue.size() >= queue_frames_) {
    c.queue.pop_front();  // a slow client loses its oldest, as Foxglove's own servers do
    ++dropped_;
  }
  c.queue.emplace_back(binary, std::move(frame));
  c.cv.notify_one();
}

int FoxgloveEndpoint::OnConnect(const mg_connection* conn, void* self) {
  return static_cast<FoxgloveEndpoint*>(self)->allowed_(conn) ? 0 : 1;
}

void FoxgloveEndpoint::OnReady(mg_connection* conn, void* self) {
  auto* e = static_cast<FoxgloveEndpoint*>(self);
  auto c = std::make_shared<Client>();
  c->conn = conn;
  const nlohmann::json info = {{"op", "serverInfo"},
                               {"name", "flotilla"},
                               {"capabilities", nlohmann::json::array()},
                               {"supportedEncodings", nlohmann::json::array()},
                               {"metadata", {{"flotilla", "0.1.0"}}},
                               {"sessionId", e->session_}};
  {
    std::lock_guard<std::mutex> lock(e->mu_);
    e->clients_[conn] = c;
    e->Push(*c, false, info.dump());
    e->Push(*c, false, e->AdvertiseJson());
  }
  c->sender = std::thread([e, c] { e->SendLoop(*c); });
}

int FoxgloveEndpoint::OnData(mg_connection* conn, int bits, char* data, size_t len, void* self) {
  auto* e = static_cast<FoxgloveEndpoint*>(self);
  if ((bits & 0xF) != MG_WEBSOCKET_OPCODE_TEXT || len > 65536) return 1;
  const nlohmann::json m = nlohmann::json::parse(std::string(data, len), nullptr, false);
  if (!m.is_object()) return 1;
  std::shared_ptr<Client> c;
  {
    std::lock_guard<std::mutex> lock(e->mu_);
    auto it = e->clients_.find(conn);
    if (it == e->clients_.end()) return 1;
    c = it->second;
  }
  const std::string op = m.value("op", "");
  std::lock_guard<std::mutex> cl(c->mu);
  if (op == "subscribe" && m.contains("subscriptions") && m["subscriptions"].is_array()) {
    for (const auto& s : m["subscriptions"]) {
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !s["id"].is_number_unsigned() ||
          !s["channelId"].is_number_unsigned()) {
        continue;
      }
      const uint32_t id = s["id"].get<uint32_t>(), ch = s["channelId"].get<uint32_t>();
      if (c->subs.count(id) || c->by_channel.count(ch)) continue;  // one subscription a channel, ids not reused
      c->subs[id] = ch;
      c->by_channel[ch] = id;
    }
  } else if (op == "unsubscribe" && m.contains("subscriptionIds") && m["subscriptionIds"].is_array()) {
    for (const auto& id : m["subscriptionIds"]) {
      if (!id.is_number_unsigned()) continue;
      auto it = c->subs.find(id.get<uint32_t>());
      if (it == c->subs.end()) continue;
      c->by_channel.erase(it->second);
      c->subs.erase(it);
    }
  }
  return 1;
}

void FoxgloveEndpoint::OnClose(const mg_connection* conn, void* self) {
  auto* e = static_cast<FoxgloveEndpoint*>(self);
  std::shared_ptr<Client> c;
  {
    std::lock_guard<std::mutex> lock(e->mu_);
    auto it = e->clients_.find(conn);
    if (it == e->clients_.end()) return;
    c = it->second;
    e->clients_.erase(it);
  }
  {
    std::lock_guard<std::mutex> cl(c->mu);
    c->closing = true;
    c->cv.notify_one();
  }
  if (c->sender.joinable()) c->sender.join();
}

void FoxgloveEndpoint::SendLoop(Client& c) {
  for (;;) {
    std::pair<bool, std::string> f;
    {
      std::unique_lock<std::mutex> lock(c.mu);
      c.cv.wait(lock, [&] { return c.closing || !c.queue.empty(); });
      if (c.closing) return;
      f = std::move(c.queue.front());
      c.queue.pop_front();
    }
    if (mg_websocket_write(c.conn, f.first ? MG_WEBSOCKET_OPCODE_BINARY : MG_WEBSOCKET_OPCODE_TEXT, f.second.data(),
                           f.second.size()) <= 0) {
      std::unique_lock<std::mutex> lock(c.mu);
      c.queue.clear();
      c.cv.wait(lock, [&] { return c.closing; });
      return;
    }
  }
}

}  // namespace flotilla::monitor
