// Who wrote a sample. Every flotilla process names itself on each of its
// writers (the writer's user data: role, run, process index), and a reader
// learns, per publication, that claim and the participant that holds the
// writer. Without DDS Security a claim is only a claim: the world binds each
// process index to the first participant that claims it before the clock
// runs, and trusts nobody else for it afterwards (world/world_host.cc).
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

namespace flotilla::bus {

enum class Role : uint8_t { kUnknown, kWorld, kAgent, kLauncher, kMonitor, kReplay };
const char* RoleName(Role r);

struct Identity {
  Role role = Role::kUnknown;
  uint32_t run_id = 0;  // 0: not known yet (a monitor that learns the run from the bus)
  int host = -1;        // agents: the process index
};
// "flotilla/1 role=agent run=12 host=3".
std::string EncodeIdentity(const Identity& id);
std::optional<Identity> ParseIdentity(std::string_view text);

struct Sender {
  dds_guid_t participant{};
  Identity id;  // role kUnknown: a writer that names no flotilla identity
};
bool SameParticipant(const dds_guid_t& a, const dds_guid_t& b);
// The participant's own GUID.
dds_guid_t GuidOf(dds_entity_t participant);

// The senders of one reader's samples, by publication handle, learnt from
// the reader's matched publications and kept after a writer leaves (its
// last samples may still be in the reader). Not thread-safe: one per thread
// that takes from the reader.
class Senders {
 public:
  explicit Senders(dds_entity_t reader = 0) : reader_(reader) {}
  // nullptr: a publication the reader never matched.
  const Sender* Of(dds_instance_handle_t publication);

 private:
  void Refresh();
  dds_entity_t reader_;
  uint32_t seen_total_ = UINT32_MAX;
  std::unordered_map<dds_instance_handle_t, Sender> known_;
};

}  // namespace flotilla::bus
