#include "deploy/io/hosts_io.h"

#include <arpa/inet.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <set>

#include "deploy/io/run_plan.h"

namespace flotilla::deploy {

namespace {

namespace fs = std::filesystem;

Status Bad(const std::string& at, const std::string& what) { return Status::InvalidArgument(at + ": " + what); }

// Names, users and ssh hosts reach a command line: letters, digits and
// ._- only, and never a leading '-' (ssh would take it as an option).
bool Plain(const std::string& s) {
  if (s.empty() || s.front() == '-') return false;
  return std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isalnum(c) || c == '.' || c == '_' || c == '-'; });
}

Status CheckAddress(const std::string& address, const std::string& at) {
  in_addr a{};
  if (inet_pton(AF_INET, address.c_str(), &a) != 1) return Bad(at, "address \"" + address + "\" is not an IPv4 address");
  const uint32_t v = ntohl(a.s_addr);
  if (v == 0 || v == 0xffffffffu || (v >> 28) == 0xe) {
    return Bad(at, "address " + address + " is not one a host can have (unspecified, broadcast or multicast)");
  }
  return Status::Ok();
}

// ssh refuses a key others can read, with a message that names neither
// the host nor the hosts file: say it here instead.
Status CheckIdentity(const fs::path& file, const std::string& at) {
  struct stat st {};
  if (stat(file.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return Bad(at, "no identity file " + file.string());
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return Bad(at, "identity file " + file.string() + " has permissions " + mode +
                       ", which ssh refuses as too open (chmod 600 it)");
  }
  return Status::Ok();
}

// The ssh options the launcher sets itself (ssh takes the first value it
// is given, and the launcher's come first): each has a field of its own,
// or is how the launcher must talk to the host.
const char* OwnField(std::string key) {
  std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
  if (key == "port") return "give the port as the ssh block's `port` field";
  if (key == "user") return "give the user as the ssh block's `user` field";
  if (key == "hostname") return "give what ssh connects to as the ssh block's `host` field";
  if (key == "identityfile") return "give the key as the ssh block's `identity_file` field";
  if (key == "batchmode") return "the launcher never waits for a password (BatchMode=yes)";
  if (key == "requesttty") return "the session has no terminal (ssh -T)";
  return nullptr;
}

StatusOr<SshReach> SshFromProto(const pb::SshHost& s, const HostSpec& h, const SourceMap& where,
                                const std::string& hosts_path) {
  SshReach r;
  r.user = s.user();
  if (!r.user.empty() && !Plain(r.user)) return Bad(where.At("user"), "ssh user \"" + r.user + "\" is not a plain name");
  r.host = s.host().empty() ? h.address : s.host();
  if (!Plain(r.host)) return Bad(where.At("host"), "ssh host \"" + r.host + "\" is not a plain host name or address");
  if (s.port() > 65535) return Bad(where.At("port"), "ssh port " + std::to_string(s.port()) + " is not a port");
  if (s.port() != 0) r.port = static_cast<int>(s.port());
  if (!s.identity_file().empty()) {
    fs::path file = s.identity_file();
    if (file.is_relative()) file = fs::path(hosts_path).parent_path() / file;
    file = fs::absolute(file).lexically_normal();
    if (Status st = CheckIdentity(file, where.At("identity_file")); !st.ok()) return st;
    r.identity_file = file.string();
  }
  for (int i = 0; i < s.option_size(); ++i) {
    const std::string& o = s.option(i);
    const size_t eq = o.find('=');
    const std::string key = o.substr(0, eq);
    const bool ok = eq != std::string::npos && eq > 0 &&
                    std::all_of(key.begin(), key.end(), [](unsigned char c) { return std::isalnum(c); }) &&
                    o.find_first_of(" \t\n\"'\\") == std::string::npos;
    if (!ok) return Bad(where.At("option", i), "ssh option \"" + o + "\" is not KEY=VALUE (one word)");
    if (const char* field = OwnField(key)) {
      return Bad(where.At("option", i), "ssh option \"" + o + "\" would be overridden by the launcher's own; " + field);
    }
    r.options.push_back(o);
  }
  return r;
}

StatusOr<HostSpec> HostFromProto(const pb::Host& p, const SourceMap& where, const std::string& hosts_path) {
  HostSpec h;
  h.name = p.name();
  if (!Plain(h.name)) return Bad(where.At("name"), "a host needs a name of letters, digits and ._- (got \"" + h.name + "\")");
  h.address = p.address();
  if (h.address.empty()) return Bad(where.At("address"), "host " + h.name + " has no address");
  if (Status s = CheckAddress(h.address, where.At("address")); !s.ok()) return s;
  h.interface = p.interface();
  if (!h.interface.empty() && !Plain(h.interface)) {
    return Bad(where.At("interface"), "interface \"" + h.interface + "\" is not an interface name");
  }
  switch (p.reach_case()) {
    case pb::Host::kLocal:
      h.local = true;
      break;
    case pb::Host::kSsh: {
      auto r = SshFromProto(p.ssh(), h, where.Nested("ssh"), hosts_path);
      if (!r.ok()) return r.status();
      h.ssh = std::move(r).value();
      break;
    }
    default:
      return Bad(where.At("name"), "host " + h.name + " says neither how to reach it: give local {} or ssh { ... }");
  }
  h.install_dir = p.install_dir();
  if (!h.install_dir.empty() && fs::path(h.install_dir).is_relative()) {
    return Bad(where.At("install_dir"), "install_dir must be an absolute path on " + h.name);
  }
  // It reaches the remote shell's command line: plain path parts only.
  if (!h.install_dir.empty() &&
      !std::all_of(h.install_dir.begin(), h.install_dir.end(),
                   [](unsigned char c) { return std::isalnum(c) || c == '.' || c == '_' || c == '-' || c == '/'; })) {
    return Bad(where.At("install_dir"), "install_dir \"" + h.install_dir + "\" is not a plain path (letters, digits, ._-/)");
  }
  if (p.robots() > kMaxSwarmRobots) return Bad(where.At("robots"), "more robots than a swarm may have");
  h.robots = static_cast<int>(p.robots());
  return h;
}

StatusOr<int> HostNamed(const HostsFile& f, const std::string& name, const std::string& at, const std::string& what) {
  if (name.empty()) return 0;
  for (size_t i = 0; i < f.hosts.size(); ++i) {
    if (f.hosts[i].name == name) return static_cast<int>(i);
  }
  return Bad(at, what + " \"" + name + "\" is none of the hosts");
}

}  // namespace

StatusOr<HostsFile> HostsFromProto(const pb::Hosts& msg, const SourceMap& where) {
  HostsFile f;
  f.path = where.path();
  if (msg.host_size() == 0) return Bad(where.path(), "no host: a hosts file lists at least one");
  std::set<std::string> names, addresses;
  int locals = 0;
  for (int i = 0; i < msg.host_size(); ++i) {
    const SourceMap at = where.Nested("host", i);
    auto h = HostFromProto(msg.host(i), at, where.path());
    if (!h.ok()) return h.status();
    if (!names.insert(h->name).second) return Bad(at.At("name"), "a second host named " + h->name);
    if (!addresses.insert(h->address).second) {
      return Bad(at.At("address"), "host " + h->name + " has the address of another host (" + h->address + ")");
    }
    if (h->local && ++locals > 1) return Bad(at.At("local"), "a second local host: only the launcher's own is local");
    f.hosts.push_back(std::move(h).value());
  }
  auto world = HostNamed(f, msg.world_host(), where.At("world_host"), "world_host");
  if (!world.ok()) return world.status();
  f.world = *world;
  auto monitor = HostNamed(f, msg.monitor_host(), where.At("monitor_host"), "monitor_host");
  if (!monitor.ok()) return monitor.status();
  f.monitor = *monitor;
  if (msg.monitor_host().empty()) {  // the launcher's own, where its observer is
    for (size_t i = 0; i < f.hosts.size(); ++i) {
      if (f.hosts[i].local) f.monitor = static_cast<int>(i);
    }
  }
  return f;
}

StatusOr<HostsFile> LoadHosts(const std::string& path) {
  auto parsed = LoadTextproto<pb::Hosts>(path);
  if (!parsed.ok()) return parsed.status();
  return HostsFromProto(parsed->message, parsed->map());
}

StatusOr<std::vector<Placement>> PlaceRobots(const HostsFile& f, int modules, int robots_per_process) {
  const int k = std::max(1, robots_per_process);
  const int processes = (modules + k - 1) / k;
  int asked = 0, asked_robots = 0, sharing = 0;  // processes and robots asked for, hosts sharing the rest
  for (const HostSpec& h : f.hosts) {
    sharing += h.robots == 0;
    asked_robots += h.robots;
    // Processes never straddle hosts: only the swarm's last may be short.
    if (h.robots % k != 0 && asked_robots != modules) {
      return Bad(f.path, "host " + h.name + " takes " + std::to_string(h.robots) +
                             " robots, not a whole number of agent processes of " + std::to_string(k) + " robots");
    }
    asked += (h.robots + k - 1) / k;
  }
  if (asked_robots > modules) {
    return Bad(f.path, "the hosts take " + std::to_string(asked_robots) + " robots, more than the swarm's " +
                           std::to_string(modules));
  }
  const int rest = processes - asked;
  if (rest > 0 && sharing == 0) {
    return Bad(f.path, "the hosts take " + std::to_string(asked_robots) + " of the swarm's " +
                           std::to_string(modules) + " robots: give a host robots: 0 to take the rest");
  }
  std::vector<Placement> out;
  int next = 0, shared = 0;
  for (size_t i = 0; i < f.hosts.size(); ++i) {
    const HostSpec& h = f.hosts[i];
    Placement p;
    p.host = static_cast<int>(i);
    p.first_process = next;
    // The first rest % sharing of the sharing hosts take one more.
    p.processes = h.robots > 0 ? (h.robots + k - 1) / k : rest / sharing + (shared++ < rest % sharing ? 1 : 0);
    p.first_robot = std::min(modules, next * k);
    p.robots = std::min(modules, (next + p.processes) * k) - p.first_robot;
    next += p.processes;
    out.push_back(p);
  }
  return out;
}

}  // namespace flotilla::deploy
