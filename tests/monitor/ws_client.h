// A small blocking HTTP and WebSocket client for the web server's tests
// (RFC 6455 framing: client frames masked, server frames not), on loopback.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <optional>
#include <string>
#include <vector>

namespace flotilla::testing {

class Conn {
 public:
  // Connects to 127.0.0.1:port; `rcvbuf` > 0 shrinks the receive buffer.
  explicit Conn(int port, int rcvbuf = 0) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    if (rcvbuf > 0) setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_port = htons(static_cast<uint16_t>(port));
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = connect(fd_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0;
  }
  ~Conn() {
    if (fd_ >= 0) close(fd_);
  }
  Conn(const Conn&) = delete;
  Conn& operator=(const Conn&) = delete;
  bool ok() const { return ok_; }

  void Send(const std::string& s) {
    size_t at = 0;
    while (at < s.size()) {
      const ssize_t n = write(fd_, s.data() + at, s.size() - at);
      if (n <= 0) return;
      at += static_cast<size_t>(n);
    }
  }
  // Reads what is there within `ms` (at least one byte, or nothing).
  bool ReadSome(int ms) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, ms) <= 0) return false;
    char buf[65536];
    const ssize_t n = read(fd_, buf, sizeof buf);
    if (n <= 0) {
      closed_ = true;
      return false;
    }
    in_.append(buf, static_cast<size_t>(n));
    return true;
  }
  bool closed() const { return closed_; }

  // An HTTP response's head and body (Content-Length), within `ms` of reading.
  struct Response {
    int status = 0;
    std::string head, body;
  };
  std::optional<Response> ReadResponse(int ms = 5000) {
    for (int waited = 0; waited < ms; waited += 50) {
      const size_t end = in_.find("\r\n\r\n");
      if (end != std::string::npos) {
        Response r;
        r.head = in_.substr(0, end);
        r.status = std::atoi(r.head.substr(9, 3).c_str());
        size_t length = 0;
        if (const size_t cl = Lower(r.head).find("content-length:"); cl != std::string::npos) {
          length = std::strtoul(r.head.c_str() + cl + 15, nullptr, 10);
        }
        if (r.status == 101) {
          in_.erase(0, end + 4);
          return r;
        }
        if (in_.size() >= end + 4 + length) {
          r.body = in_.substr(end + 4, length);
          in_.erase(0, end + 4 + length);
          return r;
        }
      }
      if (!ReadSome(50) && closed_) break;
    }
    return std::nullopt;
  }

  // A WebSocket message: opcode 1 text, 2 binary, 8 close.
  struct Message {
    int opcode = 0;
    std::string data;
  };
  std::optional<Message> ReadMessage(int ms = 5000) {
    for (int waited = 0; waited <= ms; waited += 20) {
      if (in_.size() >= 2) {
        const auto b0 = static_cast<uint8_t>(in_[0]), b1 = static_cast<uint8_t>(in_[1]);
        size_t len = b1 & 0x7F, at = 2;
        if (len == 126 && in_.size() >= 4) {
          len = (static_cast<uint8_t>(in_[2]) << 8) | static_cast<uint8_t>(in_[3]);
          at = 4;
        } else if (len == 127 && in_.size() >= 10) {
          len = 0;
          for (int i = 0; i < 8; ++i) len = (len << 8) | static_cast<uint8_t>(in_[2 + i]);
          at = 10;
        }
        if ((b1 & 0x7F) < 126 || at > 2) {
          if (in_.size() >= at + len) {
            Message m{b0 & 0x0F, in_.substr(at, len)};
            in_.erase(0, at + len);
            if (m.opcode == 9) {  // ping: answer, read on
              SendFrame(10, m.data);
              continue;
            }
            return m;
          }
        }
      }
      if (!ReadSome(20) && closed_) break;
    }
    return std::nullopt;
  }
  void SendText(const std::string& s) { SendFrame(1, s); }

  static std::string Lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  }

 private:
  void SendFrame(int opcode, const std::string& s) {
    std::string f;
    f.push_back(static_cast<char>(0x80 | opcode));
    if (s.size() < 126) {
      f.push_back(static_cast<char>(0x80 | s.size()));
    } else {
      f.push_back(static_cast<char>(0x80 | 126));
      f.push_back(static_cast<char>(s.size() >> 8));
      f.push_back(static_cast<char>(s.size() & 0xFF));
    }
    const char mask[4] = {0x12, 0x34, 0x56, 0x78};
    f.append(mask, 4);
    for (size_t i = 0; i < s.size(); ++i) f.push_back(static_cast<char>(s[i] ^ mask[i % 4]));
    Send(f);
  }

  int fd_ = -1;
  bool ok_ = false, closed_ = false;
  std::string in_;
};

// "GET path HTTP/1.1" with the headers given.
inline std::string Get(const std::string& path, int port, const std::vector<std::string>& headers = {},
                       const std::string& method = "GET") {
  std::string r = method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n";
  for (const std::string& h : headers) r += h + "\r\n";
  return r + "Connection: close\r\n\r\n";
}

inline std::string Upgrade(const std::string& path, int port, const std::vector<std::string>& headers = {}) {
  std::string r = "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                  "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                  "Sec-WebSocket-Version: 13\r\n";
  for (const std::string& h : headers) r += h + "\r\n";
  return r + "\r\n";
}

}  // namespace flotilla::testing
