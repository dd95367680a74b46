// The dashboard's web server over real sockets on loopback: the page, the
// token and the origin rules, run controls from a client, and a client
// that never reads, which must slow nobody else.
#include "monitor/web_server.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "tests/monitor/ws_client.h"

namespace flotilla::monitor {
namespace {

using testing::Conn;

std::unique_ptr<WebServer> Serve(WebOptions o, WebServer::CommandHandler h = nullptr) {
  auto s = WebServer::Start(o, std::move(h));
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? std::move(s).value() : nullptr;
}

WebOptions Loopback() {
  WebOptions o;
  o.listen = "127.0.0.1:0";
  return o;
}

// A scene of `robots` robots in a tank, `seq` its number.
std::shared_ptr<const Scene> TankScene(uint64_t seq, int robots) {
  auto s = std::make_shared<Scene>();
  s->seq = seq;
  s->run_version = 1;
  s->hello = std::make_shared<const std::string>("{\"type\":\"hello\"}");
  s->spatial = true;
  s->pose_seq = seq;
  s->sim_t = static_cast<double>(seq);
  s->robots.resize(robots);
  s->qx.assign(robots, static_cast<int16_t>(seq));
  s->qy.assign(robots, 0);
  s->qyaw.assign(robots, 0);
  s->run_json = "{\"seq\":" + std::to_string(seq) + "}";
  return s;
}

TEST(WebServerTest, ServesThePageOnLoopbackAndOnlyToLoopbackNames) {
  auto server = Serve(Loopback());
  ASSERT_TRUE(server);
  EXPECT_FALSE(server->token_required());
  const int port = server->port();
  {
    Conn c(port);
    c.Send(testing::Get("/", port));
    auto r = c.ReadResponse();
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_NE(r->head.find("text/html"), std::string::npos);
    EXPECT_NE(r->body.find("flotilla"), std::string::npos);
  }
  {
    Conn c(port);
    c.Send(testing::Get("/main.js", port));
    auto r = c.ReadResponse();
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_NE(r->head.find("text/javascript"), std::string::npos);
  }
  {
    Conn c(port);
    c.Send(testing::Get("/../../etc/passwd", port));
    auto r = c.ReadResponse();
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 404);
  }
  {
    // DNS rebinding: a page of another name that resolves to 127.0.0.1.
    Conn c(port);
    c.Send("GET / HTTP/1.1\r\nHost: attacker.example:" + std::to_string(port) + "\r\nConnection: close\r\n\r\n");
    auto r = c.ReadResponse();
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 403);
  }
  {
    Conn c(port);
    c.Send(testing::Get("/", port, {"Content-Length: 0"}, "POST"));
    auto r = c.ReadResponse();
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 405);
  }
}

TEST(WebServerTest, OffLoopbackThePageTheStreamAndTheControlsNeedTheToken) {
  std::atomic<int> commands{0};
  WebOptions o;
  o.listen = "0.0.0.0:0";  // every interface: reached here through loopback only
  auto server = Serve(o, [&](const std::string&) { ++commands; });
  ASSERT_TRUE(server);
  ASSERT_TRUE(server->token_required());
  const int port = server->port();
  const std::string url = server->url();
  const std::string token = url.substr(url.find("token=") + 6);
  ASSERT_EQ(token.size(), 32u) << url;
  server->Publish(TankScene(1, 4));
  auto status = [&](const std::string& path, const std::vector<std::string>& headers = {}) {
    Conn c(port);
    c.Send(testing::Get(path, port, headers));
    auto r = c.ReadResponse();
    return r ? r->status : -1;
  };
  EXPECT_EQ(status("/"), 403);
  EXPECT_EQ(status("/main.js"), 403);
  EXPECT_EQ(status("/?token=0123456789abcdef0123456789abcdef"), 403);
  // The token in the URL opens the page and sets the cookie the rest uses.
  {
    Conn c(port);
    c.Send(testing::Get("/?token=" + token, port));
    auto r = c.ReadResponse();
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_NE(r->head.find("Set-Cookie: flotilla_token=" + token), std::string::npos) << r->head;
    EXPECT_NE(r->head.find("HttpOnly"), std::string::npos);
  }
  EXPECT_EQ(status("/main.js", {"Cookie: flotilla_token=" + token}), 200);
  // The stream and its controls: refused without the token.
  {
    Conn c(port);
    c.Send(testing::Upgrade("/ws", port));
    auto r = c.ReadResponse(2000);
    EXPECT_TRUE(!r || r->status != 101);
    c.SendText("{\"op\":\"stop\"}");
  }
  {
    Conn c(port);
    c.Send(testing::Upgrade("/ws", port, {"Cookie: flotilla_token=" + token}));
    auto r = c.ReadResponse();
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 101);
    auto hello = c.ReadMessage();
    ASSERT_TRUE(hello);
    EXPECT_EQ(hello->data, "{\"type\":\"hello\"}");
    c.SendText("{\"op\":\"pause\"}");
    for (int i = 0; i < 100 && commands.load() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(commands.load(), 1) << "only the client with the token was heard";
  EXPECT_GE(server->stats().refused, 4u);
}

TEST(WebServerTest, AStreamFromAnotherSiteIsRefused) {
  auto server = Serve(Loopback());
  ASSERT_TRUE(server);
  const int port = server->port();
  Conn evil(port);
  evil.Send(testing::Upgrade("/ws", port, {"Origin: http://attacker.example"}));
  auto r = evil.ReadResponse(2000);
  EXPECT_TRUE(!r || r->status != 101);
  Conn own(port);
  own.Send(testing::Upgrade("/ws", port, {"Origin: http://127.0.0.1:" + std::to_string(port)}));
  r = own.ReadResponse();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 101);
}

TEST(WebServerTest, CommandsReachTheMonitorAndPingsAreAnswered) {
  std::mutex mu;
  std::vector<std::string> got;
  auto server = Serve(Loopback(), [&](const std::string& json) {
    std::lock_guard<std::mutex> lock(mu);
    got.push_back(json);
  });
  ASSERT_TRUE(server);
  const int port = server->port();
  Conn c(port);
  c.Send(testing::Upgrade("/ws", port));
  ASSERT_TRUE(c.ReadResponse());
  c.SendText("{\"op\":\"rate\",\"value\":12.5}");
  c.SendText("not json at all");
  c.SendText("{\"op\":\"ping\",\"t\":42}");
  std::optional<Conn::Message> pong;
  for (int i = 0; i < 10 && !pong; ++i) {
    auto m = c.ReadMessage(1000);
    if (m && m->data.find("pong") != std::string::npos) pong = m;
  }
  ASSERT_TRUE(pong);
  const nlohmann::json p = nlohmann::json::parse(pong->data);
  EXPECT_EQ(p["t"], 42);
  EXPECT_GT(p["mono_ns"].get<int64_t>(), 0);
  for (int i = 0; i < 100; ++i) {
    {
      std::lock_guard<std::mutex> lock(mu);
      if (!got.empty()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::lock_guard<std::mutex> lock(mu);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(nlohmann::json::parse(got[0])["value"], 12.5);
}

// A client that never reads fills its socket and blocks its own sender;
// the latest scene still reaches a client that reads, every time.
TEST(WebServerTest, AClientThatNeverReadsSlowsNobody) {
  auto server = Serve(Loopback());
  ASSERT_TRUE(server);
  const int port = server->port();
  Conn stalled(port, /*rcvbuf*/ 4096);
  stalled.Send(testing::Upgrade("/ws", port));
  // It reads its handshake and nothing after.
  ASSERT_TRUE(stalled.ReadResponse());
  Conn reader(port);
  reader.Send(testing::Upgrade("/ws", port));
  ASSERT_TRUE(reader.ReadResponse());
  constexpr int kRobots = 20000;  // 120 kB of poses a scene: the stalled socket fills at once
  constexpr uint64_t kScenes = 60;
  uint64_t last_seen = 0;
  for (uint64_t seq = 1; seq <= kScenes; ++seq) {
    server->Publish(TankScene(seq, kRobots));  // never waits for a client
    // The reader takes what came; it may skip scenes (the latest wins).
    while (auto m = reader.ReadMessage(seq == kScenes ? 5000 : 30)) {
      if (m->opcode != 1) continue;
      const nlohmann::json j = nlohmann::json::parse(m->data, nullptr, false);
      if (j.is_object() && j.contains("run")) last_seen = j["run"]["seq"].get<uint64_t>();
      if (last_seen == kScenes) break;
    }
  }
  EXPECT_EQ(last_seen, kScenes) << "the reader must get the newest scene while the other client stalls";
  const WebStats s = server->stats();
  EXPECT_EQ(s.clients, 2);
  EXPECT_GT(s.scenes_skipped, 0u) << "the stalled client's mailbox kept only the latest";
}

TEST(WebServerTest, BadAddressesAndTakenPortsAreClearErrors) {
  WebOptions o;
  o.listen = "127.0.0.1";
  auto bad = WebServer::Start(o, nullptr);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("ADDR:PORT"), std::string::npos);
  auto first = Serve(Loopback());
  ASSERT_TRUE(first);
  o.listen = "127.0.0.1:" + std::to_string(first->port());
  auto taken = WebServer::Start(o, nullptr);
  ASSERT_FALSE(taken.ok());
  EXPECT_NE(taken.status().message().find("taken"), std::string::npos) << taken.status().message();
}

}  // namespace
}  // namespace flotilla::monitor
