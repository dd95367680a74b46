#include "monitor/web_server.h"

#include <arpa/inet.h>
#include <civetweb.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "agent/rng.h"
#include "monitor/foxglove_endpoint.h"
#include "monitor/frames.h"
#include "monitor/web_assets.h"

namespace flotilla::monitor {

std::string NewToken() {
  std::string t;
  static const char* kHex = "0123456789abcdef";
  for (int i = 0; i < 4; ++i) {
    uint32_t v = SystemRandom32();
    for (int k = 0; k < 8; ++k) {
      t += kHex[v & 15];
      v >>= 4;
    }
  }
  return t;
}

bool IsLoopback(const std::string& addr) {
  if (addr == "localhost" || addr == "::1" || addr == "[::1]") return true;
  in_addr a{};
  if (inet_pton(AF_INET, addr.c_str(), &a) != 1) return false;
  return (ntohl(a.s_addr) >> 24) == 127;
}

namespace {

// "ADDR:PORT" split at the last colon (IPv6 in brackets keeps its colons).
bool SplitHostPort(const std::string& s, std::string& host, int& port) {
  const size_t c = s.rfind(':');
  if (c == std::string::npos || c == 0) return false;
  host = s.substr(0, c);
  try {
    size_t used = 0;
    port = std::stoi(s.substr(c + 1), &used);
    if (used != s.size() - c - 1 || port < 0 || port > 65535) return false;
  } catch (...) {
    return false;
  }
  return true;
}

// Compares in time independent of where the strings differ.
bool SameSecret(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char d = 0;
  for (size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

std::string Header(const mg_request_info* ri, const char* name) {
  for (int i = 0; i < ri->num_headers; ++i) {
    if (strcasecmp(ri->http_headers[i].name, name) == 0) return ri->http_headers[i].value;
  }
  return "";
}

// The value of `key` in "a=1&b=2" or "a=1; b=2".
std::string Field(const std::string& s, const std::string& key, char sep) {
  size_t at = 0;
  while (at <= s.size()) {
    size_t end = s.find(sep, at);
    if (end == std::string::npos) end = s.size();
    std::string part = s.substr(at, end - at);
    while (!part.empty() && part.front() == ' ') part.erase(0, 1);
    if (part.compare(0, key.size() + 1, key + "=") == 0) return part.substr(key.size() + 1);
    at = end + 1;
  }
  return "";
}

struct Client {
  mg_connection* conn = nullptr;
  std::mutex mu;
  std::condition_variable cv;
  std::shared_ptr<const Scene> pending;  // the mailbox: one scene, the latest
  uint64_t sent_seq = 0;
  bool closing = false;
  bool dead = false;  // a write failed: nothing more is sent
  std::thread sender;
};

class Server final : public WebServer {
 public:
  Server(WebOptions o, CommandHandler h) : o_(std::move(o)), on_command_(std::move(h)) {}

  ~Server() override {
    if (ctx_) mg_stop(ctx_);  // closes every connection (their close handlers join the senders)
  }

  Status Init() {
    std::string host;
    int port = 0;
    if (!SplitHostPort(o_.listen, host, port)) {
      return Status::InvalidArgument("--listen " + o_.listen + ": give ADDR:PORT, e.g. 127.0.0.1:8350");
    }
    loopback_ = IsLoopback(host);
    token_required_ = o_.require_token || !loopback_;
    if (token_required_ && o_.token.empty()) o_.token = NewToken();
    if (!o_.web_root.empty()) {
      std::ifstream probe(o_.web_root + "/index.html");
      if (!probe) return Status::NotFound(o_.web_root + "/index.html: no dashboard page there");
    }
    static std::once_flag init;
    std::call_once(init, [] { mg_init_library(0); });
    const std::string threads = std::to_string(o_.max_clients + 4);
    const std::string bind = host == "localhost" ? "127.0.0.1:" + std::to_string(port) : o_.listen;
    const char* options[] = {"listening_ports",
                             bind.c_str(),
                             "num_threads",
                             threads.c_str(),
                             // A write to a client that does not read gives up after this.
                             "request_timeout_ms",
                             "5000",
                             // Idle WebSockets are pinged; one that does not answer is closed.
                             "websocket_timeout_ms",
                             "10000",
                             "enable_websocket_ping_pong",
                             "yes",
                             "enable_keep_alive",
                             "yes",
                             // Small frames (a state delta after a binary frame, a
                             // pong) must not wait for the last one's ACK (Nagle
                             // with delayed ACKs costs 40 ms).
                             "tcp_nodelay",
                             "1",
                             nullptr};
    mg_callbacks cb{};
    cb.log_message = [](const mg_connection*, const char* msg) {
      spdlog::debug("web: {}", msg);
      return 1;
    };
    ctx_ = mg_start(&cb, this, options);
    if (!ctx_) {
      return Status::FailedPrecondition("cannot listen on " + o_.listen +
                                        " (is the port taken? give another with --listen)");
    }
    mg_server_port ports[4];
    const int n = mg_get_server_ports(ctx_, 4, ports);
    port_ = n > 0 ? ports[0].port : port;
    host_ = host;
    mg_set_websocket_handler(ctx_, "/ws", &Server::OnWsConnect, &Server::OnWsReady, &Server::OnWsData,
                             &Server::OnWsClose, this);
    mg_set_request_handler(ctx_, "/", &Server::OnHttp, this);
    foxglove_ = std::make_unique<FoxgloveEndpoint>(ctx_, [this](const mg_connection* c) { return AllowFoxglove(c); });
    return Status::Ok();
  }

  void Publish(std::shared_ptr<const Scene> scene) override {
    std::lock_guard<std::mutex> lock(mu_);
    last_ = scene;  // what a new client starts from
    for (auto& [conn, c] : clients_) {
      std::lock_guard<std::mutex> cl(c->mu);
      if (c->pending && c->pending->seq != c->sent_seq) ++skipped_;
      c->pending = scene;
      c->cv.notify_one();
    }
  }

  void FoxgloveAdvertise(std::vector<FoxgloveChannel> channels) override { foxglove_->Advertise(std::move(channels)); }
  void FoxglovePublish(uint32_t channel, uint64_t time_ns, std::string_view payload) override {
    foxglove_->Publish(channel, time_ns, payload);
  }
  int foxglove_clients() const override { return foxglove_->clients(); }

  int port() const override { return port_; }
  bool token_required() const override { return token_required_; }
  std::string url() const override {
    const std::string h = host_ == "0.0.0.0" ? "127.0.0.1" : host_;
    std::string u = "http://" + h + ":" + std::to_string(port_) + "/";
    if (token_required_) u += "?token=" + o_.token;
    return u;
  }
  WebStats stats() const override {
    std::lock_guard<std::mutex> lock(mu_);
    WebStats s;
    s.clients = static_cast<int>(clients_.size());
    s.scenes_sent = sent_.load();
    s.scenes_skipped = skipped_;
    s.bytes_sent = bytes_.load();
    s.clients_dropped = dropped_.load();
    s.refused = refused_.load();
    s.foxglove_clients = foxglove_->clients();
    s.foxglove_dropped = foxglove_->dropped();
    return s;
  }

 private:
  // Whether a request may be answered: the token where one is required;
  // on loopback without one, a loopback Host (against DNS rebinding).
  bool Allowed(const mg_request_info* ri, bool* token_from_query) const {
    *token_from_query = false;
    if (!token_required_) {
      std::string host = Header(ri, "Host");
      if (const size_t c = host.rfind(':'); c != std::string::npos && host.find(']') < c) host = host.substr(0, c);
      else if (c != std::string::npos && host.find('[') == std::string::npos) host = host.substr(0, c);
      return IsLoopback(host);
    }
    const std::string q = ri->query_string ? ri->query_string : "";
    if (SameSecret(Field(q, "token", '&'), o_.token)) {
      *token_from_query = true;
      return true;
    }
    return SameSecret(Field(Header(ri, "Cookie"), "flotilla_token", ';'), o_.token);
  }

  // Foxglove: the token rules of the page; origins: none (the desktop app,
  // tools), this server's own, or Foxglove's web app.
  bool AllowFoxglove(const mg_connection* conn) {
    const mg_request_info* ri = mg_get_request_info(conn);
    bool from_query = false;
    const std::string origin = Header(ri, "Origin");
    bool origin_ok = origin.empty() || origin == "http://" + Header(ri, "Host");
    for (const std::string& o : o_.foxglove_origins) origin_ok = origin_ok || origin == o;
    if (!Allowed(ri, &from_query) || !origin_ok) {
      ++refused_;
      return false;
    }
    return true;
  }

  static int OnHttp(mg_connection* conn, void* self) {
    auto* s = static_cast<Server*>(self);
    const mg_request_info* ri = mg_get_request_info(conn);
    bool from_query = false;
    if (!s->Allowed(ri, &from_query)) {
      ++s->refused_;
      mg_send_http_error(conn, 403, "%s",
                         s->token_required_ ? "This dashboard needs the token printed with its URL.\n"
                                            : "Open the dashboard by a loopback address (127.0.0.1).\n");
      return 403;
    }
    if (strcmp(ri->request_method, "GET") != 0 && strcmp(ri->request_method, "HEAD") != 0) {
      mg_send_http_error(conn, 405, "%s", "GET only\n");
      return 405;
    }
    std::string path = ri->local_uri ? ri->local_uri : "/";
    if (path == "/") path = "/index.html";
    std::string body, type;
    if (!s->Asset(path, body, type)) {
      mg_send_http_error(conn, 404, "%s", "not found\n");
      return 404;
    }
    std::string head = "HTTP/1.1 200 OK\r\nContent-Type: " + type + "\r\nContent-Length: " +
                       std::to_string(body.size()) +
                       "\r\nCache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\n"
                       "Content-Security-Policy: default-src 'self'; connect-src 'self'; img-src 'self' data:\r\n";
    if (from_query) {
      head += "Set-Cookie: flotilla_token=" + s->o_.token + "; Path=/; HttpOnly; SameSite=Strict\r\n";
    }
    head += "\r\n";
    mg_write(conn, head.data(), head.size());
    if (strcmp(ri->request_method, "HEAD") != 0) mg_write(conn, body.data(), body.size());
    return 200;
  }

  bool Asset(const std::string& path, std::string& body, std::string& type) const {
    if (path.find("..") != std::string::npos) return false;
    for (const WebAsset& a : WebAssets()) {
      if (a.path != path) continue;
      type = a.type;
      if (o_.web_root.empty()) {
        body = a.data;
        return true;
      }
      std::ifstream in(o_.web_root + path, std::ios::binary);
      if (!in) return false;
      std::ostringstream ss;
      ss << in.rdbuf();
      body = ss.str();
      return true;
    }
    return false;
  }

  static int OnWsConnect(const mg_connection* conn, void* self) {
    auto* s = static_cast<Server*>(self);
    const mg_request_info* ri = mg_get_request_info(conn);
    bool from_query = false;
    // Same origin only (a browser always sends Origin; tools may not).
    const std::string origin = Header(ri, "Origin");
    const std::string host = Header(ri, "Host");
    const bool origin_ok = origin.empty() || origin == "http://" + host;
    std::lock_guard<std::mutex> lock(s->mu_);
    if (!s->Allowed(ri, &from_query) || !origin_ok || static_cast<int>(s->clients_.size()) >= s->o_.max_clients) {
      ++s->refused_;
      return 1;  // refuse
    }
    return 0;
  }

  static void OnWsReady(mg_connection* conn, void* self) {
    auto* s = static_cast<Server*>(self);
    auto c = std::make_shared<Client>();
    c->conn = conn;
    {
      std::lock_guard<std::mutex> lock(s->mu_);
      s->clients_[conn] = c;
      c->pending = s->last_;
    }
    c->sender = std::thread([s, c] { s->SendLoop(*c); });
  }

  static int OnWsData(mg_connection* conn, int bits, char* data, size_t len, void* self) {
    auto* s = static_cast<Server*>(self);
    const int opcode = bits & 0xF;
    if (opcode == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) return 0;
    if (opcode != MG_WEBSOCKET_OPCODE_TEXT || len > 4096) return 1;  // ignore others, keep the connection
    const nlohmann::json msg = nlohmann::json::parse(std::string(data, len), nullptr, false);
    if (!msg.is_object() || !msg.contains("op") || !msg["op"].is_string()) return 1;  // not for us
    if (msg["op"] == "ping") {
      // A clock probe, answered at once with this host's monotonic time, so
      // that the page can relate its own clock to the world's stamps.
      timespec ts{};
      clock_gettime(CLOCK_MONOTONIC, &ts);
      const nlohmann::json reply = {{"type", "pong"},
                                    {"mono_ns", static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec},
                                    {"t", msg.value("t", 0.0)}};
      const std::string text = reply.dump();
      mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_TEXT, text.data(), text.size());
      return 1;
    }
    if (s->on_command_) s->on_command_(msg.dump());
    return 1;
  }

  static void OnWsClose(const mg_connection* conn, void* self) {
    auto* s = static_cast<Server*>(self);
    std::shared_ptr<Client> c;
    {
      std::lock_guard<std::mutex> lock(s->mu_);
      auto it = s->clients_.find(const_cast<mg_connection*>(conn));
      if (it == s->clients_.end()) return;
      c = it->second;
      s->clients_.erase(it);
    }
    {
      std::lock_guard<std::mutex> cl(c->mu);
      c->closing = true;
      c->cv.notify_one();
    }
    if (c->sender.joinable()) c->sender.join();
  }

  void SendLoop(Client& c) {
    ClientFrames frames;
    for (;;) {
      std::shared_ptr<const Scene> scene;
      {
        std::unique_lock<std::mutex> lock(c.mu);
        c.cv.wait(lock, [&] { return c.closing || (c.pending && c.pending->seq != c.sent_seq); });
        if (c.closing) return;
        scene = c.pending;
        c.sent_seq = scene->seq;
      }
      for (const Frame& f : EncodeScene(*scene, frames)) {
        const int rc = mg_websocket_write(c.conn, f.binary ? MG_WEBSOCKET_OPCODE_BINARY : MG_WEBSOCKET_OPCODE_TEXT,
                                          f.data.data(), f.data.size());
        if (rc <= 0) {
          // It does not read (or is gone): it gets nothing more; its
          // connection closes when civetweb's ping goes unanswered.
          ++dropped_;
          std::unique_lock<std::mutex> lock(c.mu);
          c.dead = true;
          c.cv.wait(lock, [&] { return c.closing; });
          return;
        }
        bytes_ += f.data.size();
      }
      ++sent_;
    }
  }

  WebOptions o_;
  CommandHandler on_command_;
  mg_context* ctx_ = nullptr;
  std::unique_ptr<FoxgloveEndpoint> foxglove_;  // outlives mg_stop (its close handlers run then)
  bool loopback_ = true, token_required_ = false;
  std::string host_;
  int port_ = 0;
  mutable std::mutex mu_;
  std::map<mg_connection*, std::shared_ptr<Client>> clients_;
  std::shared_ptr<const Scene> last_;
  uint64_t skipped_ = 0;
  std::atomic<uint64_t> sent_{0}, bytes_{0}, dropped_{0}, refused_{0};

};

}  // namespace

StatusOr<std::unique_ptr<WebServer>> WebServer::Start(const WebOptions& options, CommandHandler on_command) {
  auto s = std::make_unique<Server>(options, std::move(on_command));
  if (Status st = s->Init(); !st.ok()) return st;
  return std::unique_ptr<WebServer>(std::move(s));
}

}  // namespace flotilla::monitor
