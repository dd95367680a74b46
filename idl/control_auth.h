// Run controls (stop, pause, resume, a new factor) move every robot of a
// run at once, so the world takes them only when they are signed with the
// run's control key: 32 random bytes the launcher writes into the run
// folder (control.key, readable by its owner only) and never onto the bus.
// The signature is HMAC-SHA256 over the command's fields, a sequence number
// and the sender's participant GUID, so a sample heard on the network can
// be neither altered, nor replayed, nor sent again from another participant.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>

#include "flotilla.h"
#include "idl/sender.h"
#include "synth/status.h"

namespace flotilla::bus {

using ControlKey = std::array<uint8_t, 32>;

// 32 bytes from the system's random source.
StatusOr<ControlKey> NewControlKey();
// The key file: 64 hex digits and a newline.
std::string ControlKeyText(const ControlKey& k);
StatusOr<ControlKey> ReadControlKey(const std::string& path);

// Sets c.seq (if 0: the sender's monotonic clock) and c.mac.
void SignControl(const ControlKey& key, const dds_guid_t& sender, flotilla_dds_RunControl& c);

// What the world keeps to verify: the newest sequence number per sender.
class ControlVerifier {
 public:
  explicit ControlVerifier(const ControlKey& key) : key_(key) {}
  // nullptr if the control holds; otherwise why not ("bad signature",
  // "replayed").
  const char* Check(const dds_guid_t& sender, const flotilla_dds_RunControl& c);

 private:
  ControlKey key_;
  std::map<std::array<uint8_t, 16>, uint64_t> newest_;
};

}  // namespace flotilla::bus
