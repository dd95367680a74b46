// DDS Security for one run (`swarm { security: true }`, `flotilla run
// --secure`): the launcher makes a certificate authority for the run, an
// identity for each of its processes, a governance document (only
// authenticated participants join the domain; discovery, liveliness and
// every topic's payloads are encrypted; reads and writes are access
// controlled) and a permissions document per process that names the topics
// and partitions it may write and read, all signed by the run's CA, into
// the run folder's security/ (0700, private keys 0600). The CA's own key is
// never written: once the run's identities exist nobody can make another.
// A process finds its files by its name.
#pragma once

#include <cstdint>
#include <string>

#include "flotilla.pb.h"
#include "idl/bus.h"
#include "synth/status.h"

namespace flotilla::deploy {

enum class SecureRole { kWorld, kAgent, kMonitor, kLauncher };

// One process of a run: agent processes by index. Every monitor of the run
// (the launcher's, and any started by hand on its run folder) shares one
// identity: they may all do the same, and participants are told apart by
// their GUIDs.
struct SecureProcess {
  SecureRole role = SecureRole::kWorld;
  int index = 0;
};
// "world", "agent-3", "monitor", "launcher": its files' names, and its
// certificate's common name.
std::string SecureName(const SecureProcess& p);

struct RunSecuritySpec {
  uint32_t domain = 0;
  uint32_t run_id = 0;
  int agent_processes = 0;
  int mailbox_group = 1;  // agent processes a partition (bus::MailboxGroup): each agent's grant names its own
};

// Writes `dir` (created 0700; it must not exist): ca.pem, governance.p7s,
// and for each process NAME.pem, NAME.key.pem and NAME.permissions.p7s.
Status WriteRunSecurity(const std::string& dir, const RunSecuritySpec& spec);

// The files of process `p` in `dir` (checked to exist).
StatusOr<bus::SecurityFiles> SecurityFilesOf(const std::string& dir, const SecureProcess& p);

// Process `p`'s files in a run planned `plan` (none when it is not secure;
// an error when it is and they are missing).
StatusOr<std::optional<bus::SecurityFiles>> PlannedSecurity(const pb::RunPlan& plan, const SecureProcess& p);

}  // namespace flotilla::deploy
