#include "idl/control_auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "idl/host_clock.h"

namespace flotilla::bus {

namespace {

void Put(std::string& out, const void* p, size_t n) { out.append(static_cast<const char*>(p), n); }

template <typename T>
void PutLe(std::string& out, T v) {
  for (size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<char>((static_cast<uint64_t>(v) >> (8 * i)) & 0xFF));
}

std::array<uint8_t, 32> Mac(const ControlKey& key, const dds_guid_t& sender, const flotilla_dds_RunControl& c) {
  std::string m = "flotilla run control 2";
  Put(m, sender.v, sizeof sender.v);
  PutLe(m, c.run_id);
  PutLe(m, c.command);
  PutLe(m, c.reason);
  uint64_t factor_bits = 0;
  std::memcpy(&factor_bits, &c.real_time_factor, sizeof factor_bits);
  PutLe(m, factor_bits);
  PutLe(m, c.seq);
  PutLe(m, static_cast<uint64_t>(c.intervention._length));
  if (c.intervention._buffer) Put(m, c.intervention._buffer, c.intervention._length);
  std::array<uint8_t, 32> out{};
  unsigned int len = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), reinterpret_cast<const unsigned char*>(m.data()),
       m.size(), out.data(), &len);
  return out;
}

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

StatusOr<ControlKey> NewControlKey() {
  ControlKey k{};
  if (RAND_bytes(k.data(), static_cast<int>(k.size())) != 1) {
    return Status::Unavailable("no random bytes for the run's control key");
  }
  return k;
}

std::string ControlKeyText(const ControlKey& k) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s;
  for (uint8_t b : k) {
    s.push_back(kHex[b >> 4]);
    s.push_back(kHex[b & 15]);
  }
  return s + "\n";
}

StatusOr<ControlKey> ReadControlKey(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::NotFound(path + ": cannot read the run's control key");
  std::string text;
  std::getline(in, text);
  if (text.size() != 64) return Status::InvalidArgument(path + ":1: a control key is 64 hex digits");
  ControlKey k{};
  for (size_t i = 0; i < k.size(); ++i) {
    const int hi = HexDigit(text[2 * i]), lo = HexDigit(text[2 * i + 1]);
    if (hi < 0 || lo < 0) return Status::InvalidArgument(path + ":1: a control key is 64 hex digits");
    k[i] = static_cast<uint8_t>(hi << 4 | lo);
  }
  return k;
}

void SignControl(const ControlKey& key, const dds_guid_t& sender, flotilla_dds_RunControl& c) {
  if (c.seq == 0) c.seq = static_cast<uint64_t>(MonotonicNs());
  const std::array<uint8_t, 32> mac = Mac(key, sender, c);
  std::memcpy(c.mac, mac.data(), mac.size());
}

const char* ControlVerifier::Check(const dds_guid_t& sender, const flotilla_dds_RunControl& c) {
  const std::array<uint8_t, 32> mac = Mac(key_, sender, c);
  if (CRYPTO_memcmp(mac.data(), c.mac, mac.size()) != 0) return "bad signature";
  std::array<uint8_t, 16> id{};
  std::memcpy(id.data(), sender.v, id.size());
  uint64_t& newest = newest_[id];
  if (c.seq <= newest) return "replayed";
  newest = c.seq;
  return nullptr;
}

}  // namespace flotilla::bus
